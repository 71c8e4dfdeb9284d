%YAML:1.0ss-cali{: 5
         dt: t
   øß  -
      name: cam1
      image_width: 9.
      image_height: 72
      K: !!opencv-matrix
        #rows: 3
   cols