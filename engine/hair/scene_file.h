// Scene files: JSON (nlohmann-json) read into a Scene. Every field has the default of
// defaultScene(); a file names only what differs. Unknown fields, wrong types, out-of-range or
// non-finite values are errors naming the file, the field's path and the reason, e.g.
//   scene.json: strands.count: must be an integer from 1 to 67108864 (got -3)
// and so are a field given twice and arrays or objects nested more than 32 deep, with where they are.
// The schema is the README's table; `sceneToJson(defaultScene())` is samples/strands/scenes/default.json.
#pragma once
#include "scene.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace hair {

// Reads `path`; relative asset paths in it are taken from the file's folder.
bool loadScene(const std::string& path, Scene& scene, std::string& error);
// Parses scene JSON text; `name` is used in messages, `directory` for relative asset paths.
bool parseScene(const std::string& text, const std::string& name, const std::string& directory, Scene& scene,
                std::string& error);
// Why a positive value (`given`, as the user wrote it) would not reach the GPU as one, or "": the
// GPU reads it as a 32-bit float, where a value greater than 0 can round to 0, or to a denormal
// (which GPUs may flush to 0), and one past float's range is infinite. Scene files and the command
// line's overrides both ask.
std::string positiveFloatError(double number, const std::string& given);
// Every field of `scene`, in the file format (what a scene file would say to produce it).
nlohmann::json sceneToJson(const Scene& scene);
// "auto", "geometry", "vertex" and "compute" in Expansion's order, as scene files and --expansion
// spell them.
const std::vector<const char*>& expansionNames();
const char* expansionName(Expansion expansion);
// "dftl", "ftl", "pbd_gauss_seidel", "pbd_jacobi" and "xpbd" in SolverMethod's order, as scene
// files spell them (solverName in plan.h names one).
const std::vector<const char*>& solverNames();

} // namespace hair
