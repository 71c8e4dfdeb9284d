%YAML:1.0
---
format: markerless-calibration
cameras:
   -
      name: cam1
      image_width: 96
      image_height: 72
      K: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 8.3138438763306112e+01, 0., 4.7500000000000000e+01, 0.,
             8.3138438763306112e+01, 3.5500000000000000e+01, 0., 0., 1. ]
      distortion: !!opencv-matrix
         rows: 1
         cols: 5
         dt: d
         data: [ 0., 0., 0., 0., 0. ]
      R: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1., 0., 0., 0., -9.8503046715570419e-01,
             1.7238033175224823e-01, 0., -1.7238033175224823e-01,
             -9.8503046715570419e-01 ]
      t: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 0., 8.8652742044013377e-01, 4.2159303994264139e+00 ]
   -
      name: cam2
      image_width: 96
      image_height: 72
      K: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 8.3138438763306112e+01, 0., 4.7500000000000000e+01, 0.,
             8.3138438763306112e+01, 3.5500000000000000e+01, 0., 0., 1. ]
      distortion: !!opencv-matrix
         rows: 1
         cols: 5
         dt: d
         data: [ 0., 0., 0., 0., 0. ]
      R: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ -1., 0., -1.2246467991473532e-16,
             2.1110502151634964e-17, -9.8503046715570419e-01,
             -1.7238033175224823e-01, -1.2063144086648552e-16,
             -1.7238033175224823e-01, 9.8503046715570419e-01 ]
      t: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 0., 8.8652742044013377e-01, 4.2159303994264139e+00 ]
