#include "pipeline/runtime/sensor_setup.h"

#include <stdexcept>

#include "drivers/common/transform.h"
#include "drivers/registry/registry.h"

namespace drivable::pipeline::runtime {

std::vector<SensorSetup> make_sensor_setups(const config::Config& config) {
  std::vector<SensorSetup> out;
  for (std::size_t i = 0; i < config.sensors.size(); ++i) {
    const auto& sc = config.sensors[i];
    const std::string name = sc.id.empty() ? "sensor" + std::to_string(i) : sc.id;
    const drivers::SensorModel* model = drivers::find_model(sc.model);
    if (model == nullptr) throw std::runtime_error(name + ": unknown model '" + sc.model + "'");
    auto cal = drivers::load_calibration(*model, sc.calibration);
    if (!cal.ok()) throw std::runtime_error(name + ": calibration: " + cal.error);
    drivers::DecoderOptions dopt;
    dopt.prefer_last = sc.return_choice == config::ReturnChoice::kLast;
    dopt.sensor_time = sc.time_policy == config::TimePolicy::kSensor;
    dopt.min_range_m = static_cast<float>(sc.min_range_m);
    SensorSetup s;
    s.id = name;
    s.decoder = drivers::make_decoder(*model, cal.calibration, dopt);
    if (!s.decoder) throw std::runtime_error(name + ": no decoder for model '" + sc.model + "'");
    s.geometry = drivers::make_geometry(cal.calibration, model->columns_at(sc.rpm), dopt.dual_layers ? 2 : 1);
    if (sc.cut_angle_deg) s.assembler.cut_azimuth_deg = static_cast<float>(*sc.cut_angle_deg);
    if (sc.mount) s.assembler.sensor_to_vehicle = drivers::mount_to_isometry(*sc.mount);
    s.assembler.groups_per_packet = model->groups_per_packet;
    // A calibration was expected (a file was named) but the built-in table is in use: flagged in every scan.
    s.assembler.nominal_calibration = !sc.calibration.empty() && cal.calibration.nominal;
    s.data_port = sc.port != 0 ? sc.port : model->data_port;
    // aux_port 65535 = off (config/config.h); 0 = the model's default, which may itself be none.
    s.aux_port = sc.aux_port == 65535 ? 0 : (sc.aux_port != 0 ? sc.aux_port : model->aux_port);
    s.config = sc;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace drivable::pipeline::runtime
