#include "daemon/cli.h"
#include "daemon/daemon.h"

int main(int argc, char** argv) {
  const auto cli = drivable::daemon::parse_cli(argc, argv);
  if (!cli.options) return cli.exit_code;
  return drivable::daemon::run_daemon(*cli.options);
}
