// policies_test.cpp: the two policies of ppo.hpp section 4, and how a Gaussian's action reaches
// the environment.
//
// Categorical<K> and Gaussian<D>: log-probability and entropy against their textbook formulas,
// the graph within the node count the policy declares, and its gradients against central
// differences (as autograd_test.cpp checks each op). Then Agent::env_action (section 13): a
// scaled continuous action is clipped to [-1, 1] and stretched to the environment's bounds.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace {

using ppo::Rng;
using ppo::Tape;
using ppo::Var;

using helpers::check_gradients;
using helpers::point_text;
using helpers::SmallPendulum;

// ---- the policies' distributions ------------------------------------------------------------------

template <int N>
void check_categorical(std::uint64_t seed) {
    using P = ppo::Categorical<N>;
    Rng rng(seed);
    for (int trial = 0; trial < 10; ++trial) {
        std::vector<double> logits(static_cast<std::size_t>(N));
        for (double& l : logits) l = 2.0 * rng.normal();
        // Independent reference: softmax, log p, entropy.
        double z = 0;
        for (double l : logits) z += std::exp(l);
        double reference_entropy = 0;
        for (double l : logits) reference_entropy -= std::exp(l) / z * std::log(std::exp(l) / z);
        EXPECT_NEAR(P::entropy(logits.data(), nullptr), reference_entropy, 1e-12);

        for (int a = 0; a < N; ++a) {
            const double action = a;
            const std::string what = "Categorical<" + std::to_string(N) + "> action " + std::to_string(a) + " logits " + point_text(logits);
            const double plain_lp = P::log_prob(logits.data(), nullptr, &action);
            EXPECT_NEAR(plain_lp, std::log(std::exp(logits[std::size_t(a)]) / z), 1e-12) << what;

            // The graph fits in the policy's declared node count.
            {
                Tape t(N + P::tape_nodes);
                for (double l : logits) t.constant(l);
                t.set_mark();
                P::log_prob_entropy(t, 0, 0, &action);
                EXPECT_LE(t.size() - t.mark(), P::tape_nodes);
            }
            const auto g_lp = check_gradients(
                "log_prob " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, 0, &action).log_prob; },
                [action](const std::vector<double>& l) { return P::log_prob(l.data(), nullptr, &action); });
            for (int i = 0; i < N; ++i)  // d log p_a / d logit_i = [i == a] - p_i
                EXPECT_NEAR(g_lp[std::size_t(i)], (i == a ? 1.0 : 0.0) - std::exp(logits[std::size_t(i)]) / z, 1e-12) << what;
            check_gradients(
                "entropy " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, 0, &action).entropy; },
                [](const std::vector<double>& l) { return P::entropy(l.data(), nullptr); });
            // Both together, as the loss uses them.
            check_gradients(
                "log_prob - 0.3 entropy " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) {
                    const ppo::PolicyTerms terms = P::log_prob_entropy(t, v[0].index, 0, &action);
                    return terms.log_prob - 0.3 * terms.entropy;
                },
                [action](const std::vector<double>& l) { return P::log_prob(l.data(), nullptr, &action) - 0.3 * P::entropy(l.data(), nullptr); });
        }
    }
}

TEST(AutogradPolicy, CategoricalTwo) { check_categorical<2>(41); }
TEST(AutogradPolicy, CategoricalThree) { check_categorical<3>(42); }
TEST(AutogradPolicy, CategoricalFive) { check_categorical<5>(43); }

TEST(AutogradPolicy, GaussianTwo) {
    using P = ppo::Gaussian<2>;
    Rng rng(44);
    for (int trial = 0; trial < 20; ++trial) {
        // Leaves: mean[0], mean[1], log_std[0], log_std[1].
        const std::vector<double> x{rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 0.8), rng.uniform(-1.5, 0.8)};
        std::array<double, 2> action{};
        for (int j = 0; j < 2; ++j) action[std::size_t(j)] = x[std::size_t(j)] + std::exp(x[std::size_t(2 + j)]) * rng.normal();
        const std::string what = "Gaussian<2> " + point_text(x) + " action (" + std::to_string(action[0]) + ", " + std::to_string(action[1]) + ")";

        // Independent reference: the product of two normal densities.
        double density = 1;
        for (int j = 0; j < 2; ++j) {
            const double sd = std::exp(x[std::size_t(2 + j)]), d = action[std::size_t(j)] - x[std::size_t(j)];
            density *= std::exp(-d * d / (2 * sd * sd)) / (sd * std::sqrt(2 * ppo::pi));
        }
        EXPECT_NEAR(P::log_prob(x.data(), x.data() + 2, action.data()), std::log(density), 1e-12) << what;
        EXPECT_NEAR(P::entropy(x.data(), x.data() + 2), 2 * 0.5 * std::log(2 * ppo::pi * std::exp(1.0)) + x[2] + x[3], 1e-12) << what;
        {
            Tape t(4 + P::tape_nodes);
            for (double v : x) t.constant(v);
            t.set_mark();
            P::log_prob_entropy(t, 0, 2, action.data());
            EXPECT_LE(t.size() - t.mark(), P::tape_nodes);
        }

        check_gradients(
            "log_prob " + what, x,
            [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, v[2].index, action.data()).log_prob; },
            [action](const std::vector<double>& p) { return P::log_prob(p.data(), p.data() + 2, action.data()); });
        const auto g_h = check_gradients(
            "entropy " + what, x,
            [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, v[2].index, action.data()).entropy; },
            [](const std::vector<double>& p) { return P::entropy(p.data(), p.data() + 2); });
        EXPECT_EQ(g_h[0], 0.0);  // the entropy does not depend on the mean
        EXPECT_EQ(g_h[1], 0.0);
        EXPECT_DOUBLE_EQ(g_h[2], 1.0);
        EXPECT_DOUBLE_EQ(g_h[3], 1.0);
        check_gradients(
            "log_prob + 0.1 entropy " + what, x,
            [action](Tape& t, const std::vector<Var>& v) {
                const ppo::PolicyTerms terms = P::log_prob_entropy(t, v[0].index, v[2].index, action.data());
                return terms.log_prob + 0.1 * terms.entropy;
            },
            [action](const std::vector<double>& p) { return P::log_prob(p.data(), p.data() + 2, action.data()) + 0.1 * P::entropy(p.data(), p.data() + 2); });
    }
}

// ---- actions -----------------------------------------------------------------------------------------

TEST(Actions, ScaledContinuousActionsAreClippedThenStretchedToTheBounds) {
    const double cases[][2] = {{0.0, 0.0}, {0.5, 1.0}, {-1.0, -2.0}, {3.7, 2.0}, {-12.0, -2.0}};
    for (const auto& c : cases) {
        const auto out = ppo_test::Agent<SmallPendulum>().env_action(&c[0]);
        EXPECT_DOUBLE_EQ(out[0], c[1]) << "policy action " << c[0];
    }
}

}  // namespace
