// Proleptic Gregorian calendar <-> seconds since the Unix epoch, read as UTC with no leap seconds (our own
// arithmetic in place of timegm/mktime, so no time-zone state is touched; noexcept, no allocation).
// Used by the sensor families that stamp packets with a calendar date (RoboSense MSOP header, Leishen V3.0
// trailer and DIFOP).
#pragma once

#include <cstdint>

namespace drivable::drivers {

// Days since 1970-01-01 of year-month-day (month 1..12, day 1..31; not range-checked).
[[nodiscard]] int64_t days_from_civil(int year, int month, int day) noexcept;

// Six calendar bytes as both families send them: [year - 2000, month, day, hour, minute, second].
// Returns false (seconds untouched) when a field is out of range; second 60 (a leap second) is accepted.
[[nodiscard]] bool civil_bytes_to_seconds(const uint8_t* six, int64_t& seconds) noexcept;
// Inverse of civil_bytes_to_seconds for seconds >= 0 within years 2000..2255.
void seconds_to_civil_bytes(int64_t seconds, uint8_t* six) noexcept;

}  // namespace drivable::drivers
