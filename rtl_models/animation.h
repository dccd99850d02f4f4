// Keyframe animation and skinning math shared by the glTF loader (animation
// channels, skins, morph targets) and the procedural generators (skinned
// tube). Plain C++ (no SystemC, no tinygltf); everything here is a pure
// function of its arguments.
//
// Samplers follow glTF 2.0 §3.11 / Appendix C:
//   - times strictly increasing; t <= times.front() gives the first keyframe,
//     t >= times.back() the last (clamp, no extrapolation, no looping);
//   - LINEAR: component-wise lerp, or for rotations a shortest-path slerp of
//     unit quaternions;
//   - STEP: the value of the keyframe at or before t;
//   - CUBICSPLINE: each keyframe stores (in-tangent a, value v, out-tangent b);
//     between keyframes k and k+1, with td = t_{k+1} - t_k and s = (t - t_k)/td,
//       p(s) = (2s^3 - 3s^2 + 1) v_k + td (s^3 - 2s^2 + s) b_k
//            + (-2s^3 + 3s^2) v_{k+1} + td (s^3 - s^2) a_{k+1}
//     (tangents are per second, hence the td scaling). Rotations are
//     normalised after interpolation.
// Quaternions are stored as glTF does: x, y, z, w.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace stochz {
namespace anim {

enum class Interpolation { Linear, Step, CubicSpline };

// "LINEAR" / "STEP" / "CUBICSPLINE" (glTF spelling). False if unknown.
bool parse_interpolation(const std::string& s, Interpolation& out);
const char* interpolation_name(Interpolation i);

struct Sampler {
    std::vector<double> times;   // strictly increasing, at least 1 (2 for CUBICSPLINE)
    std::vector<double> values;  // times.size() * width, or 3 * times.size() * width for
                                 // CUBICSPLINE (per keyframe: in-tangent, value, out-tangent)
    size_t width = 1;            // scalars per keyframe element (3 translation/scale,
                                 // 4 rotation, number of morph targets for weights)
    Interpolation interpolation = Interpolation::Linear;
    bool quaternion = false;     // width 4 rotation: slerp, normalise
};

// Checks the layout (sizes, increasing finite times, finite values); returns
// an empty string when valid, else a one-line description of the problem.
std::string check_sampler(const Sampler& s);

// Value at time t into out[0 .. width). The sampler must pass check_sampler.
void sample(const Sampler& s, double t, double* out);
std::vector<double> sample(const Sampler& s, double t);

// Shortest-path spherical interpolation of quaternions (normalised first;
// q1 is negated when dot(q0, q1) < 0); the result is normalised. Nearly
// parallel inputs fall back to a normalised lerp.
glm::dquat slerp_shortest(const glm::dquat& q0, const glm::dquat& q1, double s);

// glTF x, y, z, w array <-> glm quaternion.
inline glm::dquat quat_from_xyzw(const double* v) { return glm::dquat(v[3], v[0], v[1], v[2]); }

// Local node transform T * R * S (rotation need not be unit; it is normalised;
// a zero quaternion gives the identity rotation).
glm::dmat4 trs_matrix(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s);

// Linear blend skinning of one vertex: sum_k w_k * (M[j_k] * p). Weights are
// used as given (normalise them before).
glm::dvec3 skin_point(const glm::dvec3& p, const uint32_t* joints, const double* weights, size_t influences,
                      const std::vector<glm::dmat4>& joint_matrices);

}  // namespace anim
}  // namespace stochz
