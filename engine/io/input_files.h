#pragma once
//! Reading an input file whole, the one way every reader opens its file: a
//! FIFO, socket or device given as an input is refused at once (it could
//! block forever or never end), and a long read stops when SIGINT / SIGTERM
//! arrives.

#include <filesystem>
#include <string>

namespace scales {

//! The bytes of `file`. Messages start with `file` (the caller's name of it).
//! \throw MissingFile when it does not exist, cannot be opened or read, or is
//! not a regular file (a folder, a FIFO, a device). \throw Interrupted.
std::string read_input_file(const std::filesystem::path& file);

}  // namespace scales
