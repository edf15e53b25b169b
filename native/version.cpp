#include "version.h"

namespace light_transfer {
const char* version() { return LIGHT_TRANSFER_VERSION; }
}  // namespace light_transfer
