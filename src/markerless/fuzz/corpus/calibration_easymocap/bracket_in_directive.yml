%YAML:1.[
 -L
-
-