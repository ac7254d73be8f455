// Shared by the accuracy tests: renders a scene of test/scenes/ for one model exactly as `drivable-sim --scene S
// --sensor M --frames N [--mount ...]` does (tools/sim/scene_capture.h) into a temporary folder, scores it with the
// evaluation of `drivable-eval --sim` and removes the folder. Errors throw (the test then fails with the message).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "drivers/registry/registry.h"
#include "test/support/test_paths.h"
#include "tools/sim/scene_capture.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/evaluate.h"
#include "tools/simcore/scene_yaml.h"

namespace drivable::sim {

// `mount` replaces the scene's sensor pose (radians, as Pose6); the evaluation configures whatever was rendered.
// DRIVABLE_ACCURACY_PRINT=1 prints the report.
// estimate_mount: the pipeline is not given the mount (drivable-eval --estimate-mount).
inline EvalReport render_and_evaluate(const std::string& scene, const std::string& model_id, int frames,
                                      const std::optional<Pose6>& mount = std::nullopt, bool estimate_mount = false) {
  namespace fs = std::filesystem;
  const fs::path scene_path = drivable::test::source_dir() / "test" / "scenes" / (scene + ".yaml");
  const SceneResult parsed = load_scene_file(scene_path.string());
  if (!parsed.ok()) fail(parsed.errors[0].to_string());
  const drivers::SensorModel* model = drivers::find_model(model_id);
  if (model == nullptr) fail("unknown model " + model_id);
  // The process id keeps parallel ctest runs (one process per case) out of each other's folders.
  const fs::path dir = fs::temp_directory_path() /
                       ("drivable_accuracy_" + scene + "_" + model_id + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const World world(parsed.scene);
  CaptureOptions o = scene_capture_options(parsed.scene, frames, dir.string(), scene_path.string());
  if (mount) o.sweep.mount = *mount;
  auto encoder = drivers::make_encoder(*model, model->nominal, false);
  if (!encoder) fail("no encoder for " + model_id);
  write_capture(world, *model, model->nominal, *encoder, o);
  EvalOptions eo;
  eo.sim_dir = dir.string();
  eo.estimate_mount = estimate_mount;
  const EvalReport r = eval_sim(eo);
  fs::remove_all(dir);
  if (std::getenv("DRIVABLE_ACCURACY_PRINT") != nullptr)
    std::fprintf(stderr, "%s %s\n%s", scene.c_str(), model_id.c_str(), to_text(r).c_str());
  return r;
}

}  // namespace drivable::sim
