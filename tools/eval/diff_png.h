// Writes one scored frame as a PNG that shows where the pipeline's grid and the truth grid agree and differ
// (drivable-eval --diff-dir), one pixel per cell scaled by `scale`, forward (x) up and left (y) to the left.
#pragma once

#include <string>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/stage.h"
#include "tools/simcore/truth.h"

namespace drivable::tools {

// Colours: green drivable in both; red drivable predicted where the truth is not drivable (dark red where the
// truth is unknown); blue drivable in the truth only; white obstacle in both; yellow truth obstacle predicted as
// something else; magenta obstacle predicted on truth ground; grey ground-not-drivable in both; black unknown.
// Returns an error message, empty on success.
std::string write_diff_png(const sim::TruthGrid& truth, const pipeline::OutputGrid& predicted, const std::string& path,
                           int scale);

// The fusion's inputs of one frame over the same crop: red = road area M2, green = reachable area M3, blue = the
// previous area moved (M1); obstacle cells white, step cells yellow, other observed ground dark grey.
std::string write_layers_png(const sim::TruthGrid& truth, const pipeline::PerceptionBuffers& layers,
                             const std::string& path, int scale);

}  // namespace drivable::tools
