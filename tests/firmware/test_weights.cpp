#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "mocap/popcount.h"
#include "mocap/weights.h"
#include "synthetic_model.h"

using namespace mocap;

TEST_SUITE("firmware.weights") {
  TEST_CASE("reconstruction weights match a dense double-precision solve") {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int trial = 0; trial < 50; ++trial) {
      const int k = 2 + trial % (kMaxK - 1);
      const int dim = trial % 3 == 0 ? 3 : 40;  // dim < k gives a singular G that reg must fix
      Eigen::VectorXd x(dim);
      Eigen::MatrixXd a(k, dim);
      for (int i = 0; i < dim; ++i) x(i) = normal(rng);
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < dim; ++i) a(j, i) = x(i) + 0.3 * normal(rng);
      Eigen::MatrixXd g(k, k);
      for (int j = 0; j < k; ++j)
        for (int l = 0; l < k; ++l) g(j, l) = (x - a.row(j).transpose()).dot(x - a.row(l).transpose());
      // Reference: the dense system of DESIGN §4.3 in double.
      Eigen::MatrixXd reg_g = g;
      reg_g.diagonal().array() += 1e-3 * g.trace();
      Eigen::VectorXd w_ref = reg_g.fullPivLu().solve(Eigen::VectorXd::Ones(k));
      w_ref /= w_ref.sum();

      std::vector<float> gf(static_cast<size_t>(k * k));
      for (int j = 0; j < k; ++j)
        for (int l = 0; l < k; ++l) gf[static_cast<size_t>(j * k + l)] = static_cast<float>(g(j, l));
      float w[kMaxK];
      REQUIRE(reconstruction_weights<float>(gf.data(), k, 1e-3f, w));
      double sum = 0;
      for (int j = 0; j < k; ++j) {
        CHECK(w[j] == doctest::Approx(w_ref(j)).epsilon(2e-3).scale(1.0));
        sum += w[j];
      }
      CHECK(sum == doctest::Approx(1.0).epsilon(1e-5));
      double wd[kMaxK];
      REQUIRE(reconstruction_weights<double>(g.data(), k, 1e-3, wd));  // symmetric: layout irrelevant
      for (int j = 0; j < k; ++j) CHECK(wd[j] == doctest::Approx(w_ref(j)).epsilon(1e-9));
    }
  }

  TEST_CASE("reconstruction weights refuse non-finite data and out-of-range k and leave the output untouched") {
    float g[4] = {1, 0, 0, std::numeric_limits<float>::quiet_NaN()};
    float w[2] = {-7, -7};
    CHECK_FALSE(reconstruction_weights<float>(g, 2, 1e-3f, w));
    CHECK(w[0] == -7);
    CHECK_FALSE(reconstruction_weights<float>(g, 0, 1e-3f, w));
    CHECK_FALSE(reconstruction_weights<float>(g, kMaxK + 1, 1e-3f, w));
    CHECK(w[1] == -7);
  }

  TEST_CASE("the Hamming Gram equals the dot products of the binary difference vectors") {
    const int m = 2, k = 10;
    const int words = words_per_image(m);
    const std::vector<uint64_t> images = test::random_images(k + 1, m, 99, 0.3);
    const uint64_t* x = images.data();
    const uint64_t* a = images.data() + words;
    uint32_t hq[kMaxK];
    for (int j = 0; j < k; ++j) hq[j] = hamming(x, a + j * words, words);
    double gram[kMaxK * kMaxK];
    hamming_gram<double>(hq, k, [&](int32_t j, int32_t l) { return hamming(a + j * words, a + l * words, words); },
                         gram);
    auto bit = [&](const uint64_t* v, int b) { return double((v[b / 64] >> (b % 64)) & 1u); };
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < k; ++l) {
        double dot = 0;
        for (int b = 0; b < m * kTileBits; ++b)
          dot += (bit(x, b) - bit(a + j * words, b)) * (bit(x, b) - bit(a + l * words, b));
        CHECK(gram[j * k + l] == dot);
      }
  }
}
