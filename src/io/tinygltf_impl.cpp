// tinygltf's implementation, compiled here rather than taken from Debian's libtinygltf.so: that
// library's TinyGLTF object layout does not match its header under C++20 (its loader reads the
// file-system callbacks at another offset and reports "FS callback not set", or crashes).
// stb_image comes from Debian's libstb.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
