// The one translation unit that compiles tinygltf, with Draco decoding enabled (Debian's
// libtinygltf is built without it; see TOOLCHAIN.md). Images are never decoded: the baker needs
// geometry only, and not decoding keeps an image decoder off the path of untrusted files.
#define TINYGLTF_IMPLEMENTATION
#include "tinygltf_include.hpp"
