// OBJ text as CGAL 5.5's OBJ reader (CGAL::IO::read_OBJ) reads it right, and a guard run before
// that reader: what in an OBJ file the reader would misread or refuse without saying where.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <istream>
#include <streambuf>
#include <string>
#include <vector>

namespace light_transfer::detail {

/// Rewrites OBJ bytes, one at a time, into the text CGAL 5.5's read_OBJ reads as the OBJ format
/// means it.  That reader splits lines on '\n' only, skips to the next face corner with
/// `ignore(256, ' ')` (so a tab between corners hides the rest of the face) and refuses any
/// statement it does not list.  So: a UTF-8 byte order mark at the start is dropped; "\r\n" and
/// a lone '\r' end a line ('\n'); tab, vertical tab and form feed become ' '; a '\\' before a
/// line end continues the line (' '); '#' to the line end is a comment (dropped); an 'l'
/// statement (polyline, e.g. Blender's loose edges, not in CGAL's list) is dropped.
/// lines_ended() counts the file's own lines, for error messages.
class ObjNormalizer {
 public:
  /// Feeds one byte of the file; calls out(char) for each byte of the rewritten text.
  template <class Out>
  void feed(char c, Out&& out) {
    if (!bom_done_) {
      if (c == kBom[static_cast<std::size_t>(bom_matched_)]) {
        if (++bom_matched_ == 3) bom_done_ = true;
        return;
      }
      end_bom(out);
    }
    byte(c, out);
  }
  /// Ends the text (a held byte is written or dropped as the rules say).
  template <class Out>
  void finish(Out&& out) {
    if (!bom_done_) end_bom(out);
    if (backslash_ && !comment_ && !drop_line_) emit('\\', out);
    backslash_ = false;
    pending_l_ = false;
  }
  /// Lines of the file ended so far ('\n', "\r\n" or a lone '\r' each end one).
  std::uintmax_t lines_ended() const { return lines_ended_; }

 private:
  static constexpr std::array<char, 3> kBom{'\xEF', '\xBB', '\xBF'};

  /// A start that was not a whole byte order mark: its bytes are text.
  template <class Out>
  void end_bom(Out& out) {
    bom_done_ = true;
    for (int i = 0; i < bom_matched_; ++i) byte(kBom[static_cast<std::size_t>(i)], out);
  }

  template <class Out>
  void byte(char c, Out& out) {
    if (after_cr_) {
      after_cr_ = false;
      if (c == '\n') return;
    }
    if (c == '\r' || c == '\n') {
      after_cr_ = c == '\r';
      line_end(out);
      return;
    }
    if (comment_) return;
    if (drop_line_) {
      backslash_ = c == '\\';
      return;
    }
    if (backslash_) {
      backslash_ = false;
      emit('\\', out);
    }
    if (c == '\\') {
      backslash_ = true;
      return;
    }
    if (c == '#') {
      comment_ = true;
      return;
    }
    if (c == '\t' || c == '\v' || c == '\f') c = ' ';
    emit(c, out);
  }

  template <class Out>
  void line_end(Out& out) {
    ++lines_ended_;
    if (backslash_ && !comment_) {  // a continued line
      backslash_ = false;
      if (!drop_line_) emit(' ', out);
      return;
    }
    backslash_ = false;
    comment_ = false;
    drop_line_ = false;
    pending_l_ = false;
    line_start_ = true;
    out('\n');
  }

  template <class Out>
  void emit(char c, Out& out) {
    if (pending_l_) {
      pending_l_ = false;
      if (c == ' ') {
        drop_line_ = true;
        return;
      }
      out('l');
      line_start_ = false;
    } else if (line_start_) {
      if (c == 'l') {
        pending_l_ = true;
        return;
      }
      if (c != ' ') line_start_ = false;
    }
    out(c);
  }

  int bom_matched_ = 0;
  bool bom_done_ = false;
  bool after_cr_ = false, backslash_ = false, comment_ = false, drop_line_ = false;
  bool pending_l_ = false, line_start_ = true;
  std::uintmax_t lines_ended_ = 0;
};

/// A read-only stream buffer over `raw` that gives ObjNormalizer's text; `poll` is called before
/// each 64 KiB of the file is read (it may throw to stop the reading).
class ObjNormalizedBuffer : public std::streambuf {
 public:
  ObjNormalizedBuffer(std::istream& raw, std::function<void()> poll);

 protected:
  int_type underflow() override;

 private:
  std::istream& raw_;
  std::function<void()> poll_;
  ObjNormalizer normalizer_;
  std::vector<char> in_, out_;
  bool done_ = false;
};

/// Walks an OBJ file's text as ObjNormalizer gives it, as CGAL 5.5's read_OBJ will read it.
/// Nothing is kept; it is not a reader.  It reports, naming the file's line:
///  - a 'v' line whose first three fields are not all numbers ("1,5", "nan", "0x1p3"), one past
///    a double's range ("1e309", which the reader cannot read) or fewer than three of them;
///  - a face corner that is not i, i/t, i//n or i/t/n with integer parts ("3.5", which the reader
///    reads as 3; "a"), an index 0, past +-2^31 - 1, a relative index before the first vertex, a
///    positive index past the file's vertices, or a corner of more than 200 bytes (the reader
///    skips at most 256 to the next corner);
///  - a UTF-16 or UTF-32 byte order mark at the start (the text is not ASCII);
///  - no 'f' line at all (a point cloud), and only then a statement the reader does not list
///    (it refuses the file without saying where).
/// @param[in] text  the file (opened in binary mode).
/// @param[in] poll  called about every 64 KiB; may throw to stop the walk.
/// @return "" when nothing is wrong, else "line N: ..." (or the point-cloud sentence).
std::string obj_reader_problem(std::istream& text, const std::function<void()>& poll);

}  // namespace light_transfer::detail
