%YAML:1.0
---
!opencv-mat.names:
   - cam1
   - cam2
0
--K-