%YAML:1.0
---
# Nominal stereo calibration of the lw6_boom camera pair.
# THIS IS THE NOMINAL DESIGN, NOT A MEASURED CALIBRATION: calibrate the real cameras
# (OpenCV stereo_calib or Linework's calibration tools) and replace this file before
# measuring anything with them. The numbers are design choices:
# - image 640 x 480 px, square pixels, 60 deg horizontal field of view:
#   fx = fy = 320 / tan(30 deg) = 554.2562584220407 px;
# - principal point at the image centre (319.5, 239.5), pixel (0, 0) being the centre
#   of the top-left pixel;
# - distortion k1 = -0.05, k2 = 0.01, p1 = p2 = k3 = 0: mild barrel, typical of a small
#   M12 lens with this field of view;
# - baseline 0.30 m, right camera along +x of the left one, parallel optical axes:
#   R = I, T = (-0.30, 0, 0) m (OpenCV convention: p_right = R p_left + T);
# - E, F, R1, R2, P1, P2, Q computed from the above by
#   linework::calibration::writeStereoCalibration (cv::stereoRectify, alpha = 0,
#   CALIB_ZERO_DISPARITY); no rms_px or standard deviations, as nothing was measured.
# Key names and conventions: calibration/include/linework/calibration/calibration_file.hpp
image_width: 640
image_height: 480
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.5425625842204079e+02, 0., 3.1950000000000000e+02, 0.,
       5.5425625842204079e+02, 2.3950000000000000e+02, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -5.0000000000000003e-02, 1.0000000000000000e-02, 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.5425625842204079e+02, 0., 3.1950000000000000e+02, 0.,
       5.5425625842204079e+02, 2.3950000000000000e+02, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -5.0000000000000003e-02, 1.0000000000000000e-02, 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -2.9999999999999999e-01, 0., 0. ]
E: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 0., 0., 0., 0., 0., 2.9999999999999999e-01, 0.,
       -2.9999999999999999e-01, 0. ]
F: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 0., 0., 0., 0., 0., 5.4126587736527405e-04, 0.,
       -5.4126587736527405e-04, 0. ]
R1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
R2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
P1: !!opencv-matrix
   rows: 3
   cols: 4
   dt: d
   data: [ 5.4918620233444256e+02, 0., 3.1950000000000000e+02, 0., 0.,
       5.4918620233444256e+02, 2.3950000000000000e+02, 0., 0., 0., 1.,
       0. ]
P2: !!opencv-matrix
   rows: 3
   cols: 4
   dt: d
   data: [ 5.4918620233444256e+02, 0., 3.1950000000000000e+02,
       -1.6475586070033276e+02, 0., 5.4918620233444256e+02,
       2.3950000000000000e+02, 0., 0., 0., 1., 0. ]
Q: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1., 0., 0., -3.1950000000000000e+02, 0., 1., 0.,
       -2.3950000000000000e+02, 0., 0., 0., 5.4918620233444256e+02, 0.,
       0., 3.3333333333333335e+00, 0. ]
