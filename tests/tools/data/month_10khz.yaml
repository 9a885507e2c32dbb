# A month of a fixed IMU at 10 kHz: 2.7e10 samples, more than `rins allan` can keep in memory;
# refused by its resource estimate before anything is allocated.
name: month_10khz
run: {rate_hz: 10000, duration_s: 2678400}
site: {latitude_deg: 39.98, longitude_deg: 116.34}
rotation: {segments: []}
