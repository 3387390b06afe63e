// Whole-file reads and atomic writes, shared by every text and JSON file moeps writes.
#pragma once

#include <string>

namespace moeps {

// Writes path.tmp, then renames it over path: a reader never sees half a file. On any failure (cannot
// create, disk full, rename refused) path.tmp is removed and std::runtime_error says "path: cannot be
// written: <reason from the system>"; path itself is then left as it was.
void WriteTextAtomically(const std::string& path, const std::string& text);

// The whole file. std::invalid_argument "path: is a directory" or "path: <reason from the system>" (for
// example "No such file or directory", "Permission denied") if it cannot be read.
std::string ReadTextFile(const std::string& path);

}  // namespace moeps
