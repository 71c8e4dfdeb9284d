%YAML:1.
---
!n -1
m
-