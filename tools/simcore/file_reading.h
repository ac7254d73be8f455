// The shared parts of the file readers of kitti.h and truth.h: opening a binary file with its size, and reading a
// text file line by line with "path:line: message" errors. Setup code.
#pragma once

#include <fstream>
#include <string>

namespace drivable::sim {

// Opens `path` for binary reading: false with `error` = "path: cannot open" when it does not open; else `size` is
// its length in bytes as tellg gives it (negative when the stream cannot tell), the stream back at the start.
inline bool open_binary(const std::string& path, std::ifstream& in, std::streamoff& size, std::string& error) {
  in.open(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot open";
    return false;
  }
  in.seekg(0, std::ios::end);
  size = in.tellg();
  in.seekg(0, std::ios::beg);
  return true;
}

// Calls `each(line)` for every line of `path` in order (line endings removed by std::getline); `each` returns an
// empty string to go on, or what is wrong with the line. Returns false with `error` set to "path: cannot open" or
// "path:N: <what each said>" (N counts from 1) at the first failure.
template <class Each>
bool read_text_lines(const std::string& path, std::string& error, Each&& each) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open";
    return false;
  }
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string wrong = each(line);
    if (!wrong.empty()) {
      error = path + ":" + std::to_string(n) + ": " + wrong;
      return false;
    }
  }
  return true;
}

}  // namespace drivable::sim
