# Sourced by the build scripts: fetch a Debian *source* package through a private apt
# configuration so that the system's sources list, package lists and caches stay untouched.
#   apt_private_source <state-dir> <deb-src line> <package>[=version]
# Unpacks into the current directory.
apt_private_source() {
  local state="$1" line="$2" pkg="$3"
  mkdir -p "$state/lists/partial" "$state/archives/partial"
  printf '%s\n' "$line" >"$state/sources.list"
  local opts=(-o "Dir::Etc::SourceList=$state/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
    -o "Dir::State::Lists=$state/lists" -o "Dir::Cache=$state" -o "Dir::Cache::archives=$state/archives"
    -o "Dir::Cache::pkgcache=" -o "Dir::Cache::srcpkgcache=" -o "APT::Sandbox::User=root")
  apt-get "${opts[@]}" update -q >&2
  # Only the upstream tarball is used (Debian's patches assume its /usr layout), so a mirror
  # that lacks the .debian.tar.xz is no failure as long as the .orig tarball arrived.
  apt-get "${opts[@]}" source --download-only -q "$pkg" >&2 || true
  local orig
  orig="$(ls ./*.orig.tar.* 2>/dev/null | grep -v '\.asc$' | head -1)"
  [ -n "$orig" ] || { echo "apt_private_source: no source tarball of $pkg" >&2; return 1; }
  tar xf "$orig"
}
