// Rotation helpers in the convention of the Fetch observations (Gymnasium-Robotics' utils/rotations.py):
// MuJoCo 'xyz' Euler angles with rotating axes, from a row-major 3x3 matrix.
#pragma once

namespace tdaher::envs {

// euler = (x, y, z) of the row-major rotation matrix mat.
void mat2euler(double euler[3], const double mat[9]);
// The inverse of mat2euler: mat = Rx(x) Ry(y) Rz(z), row-major.
void euler2mat(double mat[9], const double euler[3]);

}  // namespace tdaher::envs
