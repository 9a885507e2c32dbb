# A scheme of 0.001 deg turns at 1000 deg/s, for a month: 4 million turns a day, more than a
# rotation profile stores (rotation::Profile::kMaxTurns); refused before anything is allocated.
name: tiny_turns
run: {rate_hz: 20, duration_s: 2678400}
site: {latitude_deg: 39.98, longitude_deg: 116.34}
rotation:
  segments:
    - {axis: z, angle_deg: 0.001, rate_deg_s: 1000, accel_deg_s2: 10000}
