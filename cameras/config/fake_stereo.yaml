# A stereo pair of Aravis's in-process simulated cameras (the "Fake" interface: every open of
# Fake_1 is a new simulated camera, whose clock is the host's real-time clock, so the pair's
# stamps match). `linework capture --cameras cameras/config/fake_stereo.yaml --out DIR`
# records them. For two simulated GigE Vision cameras, run arv-fake-gv-camera-0.8 twice (on
# two addresses of this host) and give their addresses or serial numbers as left and right.
# Keys: cameras/include/linework/cameras/camera_config.hpp.
driver: aravis
left: Fake_1
right: Fake_1
exposure_us: 10000
gain_db: 0
pixel_format: Mono8
frame_rate_hz: 30
trigger: free
max_pair_skew_s: 0.005
calibration: fake_stereo_calibration.yaml
