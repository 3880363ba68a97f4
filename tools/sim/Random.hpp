#pragma once
// Counter-based random numbers: every value is a pure function of (seed, keys), so results do not
// depend on thread scheduling (per-ray, per-pixel, per-frame noise without shared state).
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace coral::sim {

inline uint64_t Mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}
inline uint64_t Hash(uint64_t a, uint64_t b) { return Mix64(a ^ Mix64(b)); }
inline uint64_t Hash(uint64_t a, uint64_t b, uint64_t c) { return Hash(Hash(a, b), c); }
inline uint64_t Hash(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
    return Hash(Hash(a, b, c), d);
}
// Uniform in [0, 1).
inline double ToUnit(uint64_t h) { return double(h >> 11) * (1.0 / 9007199254740992.0); }

// A small sequential generator for procedural layout (deterministic across platforms, unlike
// the std:: distributions).
class Rng {
  public:
    explicit Rng(uint64_t seed) : state_(Mix64(seed)) {}
    uint64_t Next() { return state_ = Mix64(state_); }
    double Uniform() { return ToUnit(Next()); }
    double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
    int Int(int lo, int hi_inclusive) {
        return lo + static_cast<int>(Next() % uint64_t(hi_inclusive - lo + 1));
    }
    bool Chance(double p) { return Uniform() < p; }
    double Normal() {
        const double u1 = std::max(Uniform(), 1e-300), u2 = Uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    }

  private:
    uint64_t state_;
};

// Approximately standard normal from a hash: the sum of four 16-bit uniforms (Irwin-Hall),
// cheap enough for per-pixel and per-ray noise.
inline double HashNormal(uint64_t h) {
    const double s = double(h & 0xffff) + double((h >> 16) & 0xffff) + double((h >> 32) & 0xffff) +
                     double(h >> 48);
    return (s / 65536.0 - 2.0) * 1.7320508075688772;
}

}  // namespace coral::sim
