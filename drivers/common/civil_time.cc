#include "drivers/common/civil_time.h"

namespace drivable::drivers {

int64_t days_from_civil(int year, int month, int day) noexcept {
  // Shift the year to start in March so the leap day is the last day of the shifted year.
  const int y = month <= 2 ? year - 1 : year;
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int year_of_era = y - era * 400;
  const int shifted_month = month > 2 ? month - 3 : month + 9;
  const int day_of_year = (153 * shifted_month + 2) / 5 + day - 1;
  const int day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
  return int64_t{era} * 146097 + day_of_era - 719468;
}

bool civil_bytes_to_seconds(const uint8_t* six, int64_t& seconds) noexcept {
  const int month = six[1], day = six[2], hour = six[3], minute = six[4], second = six[5];
  if (month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 || second > 60) return false;
  seconds = days_from_civil(2000 + six[0], month, day) * 86400 + hour * 3600 + minute * 60 + second;
  return true;
}

void seconds_to_civil_bytes(int64_t seconds, uint8_t* six) noexcept {
  // Civil date from days since the epoch, the inverse of days_from_civil (March-based years again).
  const int64_t z = seconds / 86400 + 719468;
  const int64_t second_of_day = seconds % 86400;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const int64_t day_of_era = z - era * 146097;
  const int64_t year_of_era =
      (day_of_era - day_of_era / 1460 + day_of_era / 36524 - day_of_era / 146096) / 365;
  const int64_t day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
  const int64_t shifted_month = (5 * day_of_year + 2) / 153;
  const int64_t month = shifted_month < 10 ? shifted_month + 3 : shifted_month - 9;
  six[0] = static_cast<uint8_t>(year_of_era + era * 400 + (month <= 2 ? 1 : 0) - 2000);
  six[1] = static_cast<uint8_t>(month);
  six[2] = static_cast<uint8_t>(day_of_year - (153 * shifted_month + 2) / 5 + 1);
  six[3] = static_cast<uint8_t>(second_of_day / 3600);
  six[4] = static_cast<uint8_t>((second_of_day / 60) % 60);
  six[5] = static_cast<uint8_t>(second_of_day % 60);
}

}  // namespace drivable::drivers
