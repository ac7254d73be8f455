install(FILES drivabled.service DESTINATION lib/systemd/system)
install(FILES drivable.sysusers.conf DESTINATION lib/sysusers.d RENAME drivable.conf)
