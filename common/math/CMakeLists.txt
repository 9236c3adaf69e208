# kestrel_math: rotations (SO(3)), rigid transforms, frame conventions, numeric-Jacobian helper.
kestrel_library(kestrel_math SOURCES so3.cc se3.cc frames.cc DEPS Eigen3::Eigen)
