# Perturbation spec "none": the simulated truth is exactly the nominal models (Robot DB,
# stereo calibration, Environment DB) and the sensors are ideal. Use it to check that a
# pipeline is exact before adding errors. Format: sim/include/linework/sim/perturbation.hpp.
format: linework-perturbation
version: 1
description: No perturbation; truth = nominal models, ideal sensors.
