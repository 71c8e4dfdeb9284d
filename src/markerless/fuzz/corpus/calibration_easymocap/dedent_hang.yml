%YAML:1.am=es:
   - cam2
   - cam2
0
---
nam=es:
   - cam2
   - cam2
K_cam1: !!opencv-mat.0
---
nam=es:
   - cam2ri.0
-