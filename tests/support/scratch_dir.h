// Directories for a test's files that do not pile up in the temp dir.
#pragma once

#include <string>

namespace mapalign::testing {

// A fresh directory $TMPDIR/mapalign_<name>_<pid>_<n> (/tmp without TMPDIR). It is removed
// with everything in it when the test that made it ends (made outside a test, e.g. in a
// suite's set-up: when the program ends), unless that test failed: then it is kept, for the
// logs and files in it, and its path is printed.
std::string ScratchDir(const std::string& name);

}  // namespace mapalign::testing
