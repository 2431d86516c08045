// tinyobjloader compiled from its header into the fuzz build, so the parser is instrumented
// (coverage and sanitizers) instead of linking Debian's prebuilt library.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
