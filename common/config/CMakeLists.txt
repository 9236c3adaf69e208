# kestrel_config: validated YAML loading (file:line:column: key.path: what) and YAML emitting.
kestrel_library(kestrel_config SOURCES config.cc writer.cc DEPS yaml-cpp Eigen3::Eigen)
