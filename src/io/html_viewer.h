// The self-contained walkthrough page of a bake (paper §5.2's interactive walkthrough, in a
// browser): one HTML file holding the viewer bundle (viewer/: three.js from npm, bundled at
// build time by esbuild) and the .glb as base64, so it opens from disk with no network.
// The viewer draws the vertex colours with the same exposure and sRGB curve as
// `penumbra render -o X.png` (docs/ARCHITECTURE.md, "The bake and the viewer").
#pragma once
#include <string>

namespace penumbra {

// The viewer bundle next to the binary (<dir of the executable>/viewer/penumbra-viewer.js) or
// $PENUMBRA_VIEWER; InputError saying how to build it when neither exists.
std::string viewer_bundle_path();

// The page's text; InputError when the bundle cannot be read.
std::string viewer_html(const std::string& title, const std::string& glb_bytes, const std::string& bundle_path);

// Writes the page; InputError naming the path when it cannot.
void write_viewer_html(const std::string& path, const std::string& title, const std::string& glb_bytes,
                       const std::string& bundle_path);

}  // namespace penumbra
