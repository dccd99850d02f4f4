#include "animation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

namespace stochz {
namespace anim {

bool parse_interpolation(const std::string& s, Interpolation& out) {
    if (s == "LINEAR") out = Interpolation::Linear;
    else if (s == "STEP") out = Interpolation::Step;
    else if (s == "CUBICSPLINE") out = Interpolation::CubicSpline;
    else return false;
    return true;
}

const char* interpolation_name(Interpolation i) {
    switch (i) {
        case Interpolation::Linear: return "LINEAR";
        case Interpolation::Step: return "STEP";
        case Interpolation::CubicSpline: return "CUBICSPLINE";
    }
    return "?";
}

std::string check_sampler(const Sampler& s) {
    const size_t n = s.times.size();
    if (s.width == 0) return "element width is 0";
    if (n == 0) return "no keyframes";
    const bool cubic = s.interpolation == Interpolation::CubicSpline;
    if (cubic && n < 2) return "CUBICSPLINE needs at least 2 keyframes, got 1";
    if (s.quaternion && s.width != 4) return "rotation values need 4 components";
    const size_t want = n * s.width * (cubic ? 3 : 1);
    if (s.values.size() != want) {
        std::ostringstream os;
        os << "has " << s.values.size() << " output values, " << interpolation_name(s.interpolation) << " with " << n
           << " keyframes of " << s.width << " needs " << want;
        return os.str();
    }
    for (size_t k = 0; k < n; ++k) {
        if (!std::isfinite(s.times[k])) return "keyframe time " + std::to_string(k) + " is not finite";
        if (k > 0 && !(s.times[k] > s.times[k - 1])) {
            std::ostringstream os;
            os << "keyframe times must be strictly increasing (time " << k << " = " << s.times[k] << " <= time "
               << k - 1 << " = " << s.times[k - 1] << ")";
            return os.str();
        }
    }
    for (size_t i = 0; i < s.values.size(); ++i)
        if (!std::isfinite(s.values[i])) return "output value " + std::to_string(i) + " is not finite";
    if (s.quaternion) {
        const size_t stride = cubic ? 12 : 4, off = cubic ? 4 : 0;
        for (size_t k = 0; k < n; ++k) {
            const double* q = &s.values[k * stride + off];
            if (!(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] > 1e-24))
                return "rotation keyframe " + std::to_string(k) + " is a zero quaternion";
        }
    }
    return "";
}

glm::dquat slerp_shortest(const glm::dquat& q0_in, const glm::dquat& q1_in, double s) {
    const double l0 = glm::length(q0_in), l1 = glm::length(q1_in);
    const glm::dquat q0 = l0 > 0.0 ? q0_in / l0 : glm::dquat(1.0, 0.0, 0.0, 0.0);
    glm::dquat q1 = l1 > 0.0 ? q1_in / l1 : glm::dquat(1.0, 0.0, 0.0, 0.0);
    double d = glm::dot(q0, q1);
    if (d < 0.0) {
        q1 = -q1;
        d = -d;
    }
    glm::dquat r;
    if (d > 0.9999995) {
        r = q0 * (1.0 - s) + q1 * s;  // nearly parallel: lerp (then normalise)
    } else {
        const double th = std::acos(std::min(1.0, d));
        const double sn = std::sin(th);
        r = q0 * (std::sin((1.0 - s) * th) / sn) + q1 * (std::sin(s * th) / sn);
    }
    const double len = glm::length(r);
    return len > 0.0 ? r / len : glm::dquat(1.0, 0.0, 0.0, 0.0);
}

namespace {

void normalise4(double* v) {
    const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
    if (len > 0.0)
        for (int i = 0; i < 4; ++i) v[i] /= len;
}

}  // namespace

void sample(const Sampler& s, double t, double* out) {
    const size_t n = s.times.size(), w = s.width;
    const bool cubic = s.interpolation == Interpolation::CubicSpline;
    // value of keyframe k (cubic: the middle of in-tangent, value, out-tangent)
    auto value = [&](size_t k) { return cubic ? &s.values[(3 * k + 1) * w] : &s.values[k * w]; };
    auto finish = [&]() {
        if (s.quaternion) normalise4(out);
    };
    if (n == 1 || t <= s.times.front() || std::isnan(t)) {
        std::copy(value(0), value(0) + w, out);
        return finish();
    }
    if (t >= s.times.back()) {
        std::copy(value(n - 1), value(n - 1) + w, out);
        return finish();
    }
    // times[k] <= t < times[k+1]
    const size_t k = size_t(std::upper_bound(s.times.begin(), s.times.end(), t) - s.times.begin()) - 1;
    const double t0 = s.times[k], t1 = s.times[k + 1], td = t1 - t0;
    const double u = (t - t0) / td;
    switch (s.interpolation) {
        case Interpolation::Step:
            std::copy(value(k), value(k) + w, out);
            break;
        case Interpolation::Linear:
            if (s.quaternion) {
                const glm::dquat q = slerp_shortest(quat_from_xyzw(value(k)), quat_from_xyzw(value(k + 1)), u);
                out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
            } else {
                const double* a = value(k);
                const double* b = value(k + 1);
                for (size_t i = 0; i < w; ++i) out[i] = a[i] * (1.0 - u) + b[i] * u;
            }
            break;
        case Interpolation::CubicSpline: {
            const double u2 = u * u, u3 = u2 * u;
            const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
            const double* vk = &s.values[(3 * k + 1) * w];
            const double* bk = &s.values[(3 * k + 2) * w];  // out-tangent of k
            const double* vk1 = &s.values[(3 * (k + 1) + 1) * w];
            const double* ak1 = &s.values[(3 * (k + 1)) * w];  // in-tangent of k+1
            for (size_t i = 0; i < w; ++i)
                out[i] = h00 * vk[i] + td * h10 * bk[i] + h01 * vk1[i] + td * h11 * ak1[i];
            break;
        }
    }
    finish();
}

std::vector<double> sample(const Sampler& s, double t) {
    std::vector<double> v(s.width);
    sample(s, t, v.data());
    return v;
}

glm::dmat4 trs_matrix(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s) {
    const double len = glm::length(r);
    const glm::dquat q = len > 0.0 ? r / len : glm::dquat(1.0, 0.0, 0.0, 0.0);
    return glm::translate(glm::dmat4(1.0), t) * glm::mat4_cast(q) * glm::scale(glm::dmat4(1.0), s);
}

glm::dvec3 skin_point(const glm::dvec3& p, const uint32_t* joints, const double* weights, size_t influences,
                      const std::vector<glm::dmat4>& m) {
    glm::dvec3 out(0.0);
    const glm::dvec4 h(p, 1.0);
    for (size_t k = 0; k < influences; ++k) {
        if (weights[k] == 0.0) continue;
        out += weights[k] * glm::dvec3(m[joints[k]] * h);
    }
    return out;
}

}  // namespace anim
}  // namespace stochz
