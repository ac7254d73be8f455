// Model identifier -> family factory. The list is the concatenation of each family's own table, so adding a
// model to a family adds it here.
#include "drivers/registry/registry.h"

#include <vector>

#include "drivers/leishen/leishen.h"
#include "drivers/robosense/robosense.h"
#include "drivers/velodyne/velodyne.h"

namespace drivable::drivers {

std::span<const SensorModel* const> all_models() {
  static const std::vector<const SensorModel*> kAll = [] {
    std::vector<const SensorModel*> all;
    for (auto family : {velodyne_models(), robosense_models(), leishen_models()}) {
      all.insert(all.end(), family.begin(), family.end());
    }
    return all;
  }();
  return kAll;
}

const SensorModel* find_model(std::string_view id) {
  for (const SensorModel* m : all_models()) {
    if (m->id == id) return m;
  }
  return nullptr;
}

CalibrationResult load_calibration(const SensorModel& model, const std::string& path) {
  switch (model.family) {
    case Family::kVelodyne: return load_velodyne_calibration(model, path);
    case Family::kRoboSense: return load_robosense_calibration(model, path);
    case Family::kLeishen: return load_leishen_calibration(model, path);
  }
  CalibrationResult r;
  r.error = path + ":0: unknown packet family";
  return r;
}

std::unique_ptr<Decoder> make_decoder(const SensorModel& model, const Calibration& calibration,
                                      const DecoderOptions& options) {
  switch (model.family) {
    case Family::kVelodyne: return make_velodyne_decoder(model, calibration, options);
    case Family::kRoboSense: return make_robosense_decoder(model, calibration, options);
    case Family::kLeishen: return make_leishen_decoder(model, calibration, options);
  }
  return nullptr;
}

std::unique_ptr<PacketEncoder> make_encoder(const SensorModel& model, const Calibration& calibration, bool dual) {
  switch (model.family) {
    case Family::kVelodyne: return make_velodyne_encoder(model, calibration, dual);
    case Family::kRoboSense: return make_robosense_encoder(model, calibration, dual);
    case Family::kLeishen: return make_leishen_encoder(model, calibration, dual);
  }
  return nullptr;
}

}  // namespace drivable::drivers
