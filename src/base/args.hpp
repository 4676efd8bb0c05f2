// Walks a command line for the tools' option parsers: each argument in turn, and the value an
// option takes from the argument after it ("--out DIR"). Host code.
#pragma once

#include <string>

namespace vgfc {

class ArgWalker {
 public:
  ArgWalker(int argc, const char* const* argv) : argc_(argc), argv_(argv) {}

  // Moves to the next argument (the first one after the program's name); false past the last.
  bool next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    return true;
  }
  const std::string& arg() const { return arg_; }
  // The current option's value, consumed; nullptr and "<option> needs a value" in *why when the
  // command line ends first.
  const char* value(std::string* why) {
    if (i_ + 1 >= argc_) {
      *why = arg_ + " needs a value";
      return nullptr;
    }
    return argv_[++i_];
  }

 private:
  int argc_;
  const char* const* argv_;
  int i_ = 0;
  std::string arg_;
};

}  // namespace vgfc
