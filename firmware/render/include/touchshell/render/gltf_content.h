#pragma once
// The patient head as a glTF 2.0 binary (.glb), read and written with tinygltf.
//
// What the loader looks for (docs/rendering.md): meshes (or the nodes that hold them) named
// "skin" (required), "eye_L", "eye_R", "mouth" and "tongue"; one triangle primitive each,
// with POSITION, TEXCOORD_0 and optionally a base colour texture and an alpha mask (alpha
// below 0.5 is a cut-out); morph targets named by the mesh's extras.targetNames (as Blender
// writes them); and two empty nodes, "landmark.centre" and "landmark.nose_tip". Node
// transforms are applied. glTF's metres become millimetres; its axes are the content frame's.
// Other meshes are ignored (named in a warning).

#include <filesystem>

#include "touchshell/render/head_content.h"

namespace touchshell::render {

Result<HeadContent> read_head_glb(const std::filesystem::path& file);

// The head from `file`, or the generated default head when `file` is empty.
Result<HeadContent> load_head_content(const std::filesystem::path& file);

// Written atomically; textures as embedded PNG.
Status write_head_glb(const HeadContent& content, const std::filesystem::path& file);

}  // namespace touchshell::render
