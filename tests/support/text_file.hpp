// Whole text files read and written by tests.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cubexr::test {

// "" when the file cannot be read.
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Creates the parent folders.
inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace cubexr::test
