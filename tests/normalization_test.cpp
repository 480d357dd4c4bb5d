// normalization_test.cpp: the running normalization of ppo.hpp section 12, as Gymnasium's
// NormalizeObservation and NormalizeReward compute it: the running statistics against a two-pass
// computation, observations normalized, clipped and frozen at evaluation, and rewards scaled by the
// running spread of the discounted return.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace {

using helpers::SmallPendulum;

// ---- normalization ---------------------------------------------------------------------------------

// RunningMeanStd starts from Gymnasium's prior (mean 0, variance 1, weight 1e-4) and merges one
// sample at a time. A two-pass computation over the prior and the data must give the same numbers.
TEST(Normalization, RunningStatisticsMatchTwoPass) {
    constexpr int dim = 3, n = 5000;
    ppo::Rng rng(42);
    std::vector<std::array<double, dim>> data(n);
    for (auto& x : data) x = {rng.normal() * 3.0 + 5.0, rng.uniform(-1, 1), rng.normal() * 0.01 - 2.0};

    ppo::RunningMeanStd<dim> running;
    for (const auto& x : data) running.update(x.data());

    const double prior = 1e-4;
    EXPECT_DOUBLE_EQ(running.count, prior + n);
    for (int i = 0; i < dim; ++i) {
        double sum = 0;
        for (const auto& x : data) sum += x[std::size_t(i)];
        const double mean = sum / (prior + n);  // the prior's mean is 0
        double m2 = prior * (1.0 + mean * mean);  // the prior's variance 1, about the joint mean
        for (const auto& x : data) m2 += (x[std::size_t(i)] - mean) * (x[std::size_t(i)] - mean);
        const double var = m2 / (prior + n);
        EXPECT_NEAR(running.mean[std::size_t(i)], mean, 1e-12 * std::max(1.0, std::abs(mean))) << "dimension " << i;
        EXPECT_NEAR(running.var[std::size_t(i)], var, 1e-10 * var) << "dimension " << i;
    }
}

TEST(Normalization, ObservationsAreNormalizedClippedAndFrozenAtEvaluation) {
    ppo_test::Agent<SmallPendulum> agent(3);
    ppo::Rng rng(5);
    for (int k = 0; k < 2000; ++k) {
        const std::array<double, 3> raw{rng.normal() * 2 + 1, rng.normal() * 0.5, rng.normal() * 4 - 3};
        agent.prepare(raw, true);
    }
    const auto stats_before = agent.obs_stats;
    const std::array<double, 3> probe{1.0, 0.0, -3.0};
    const auto z = agent.prepare(probe, false);  // update = false: the statistics do not move
    EXPECT_EQ(agent.obs_stats.count, stats_before.count);
    for (int i = 0; i < 3; ++i) {
        const double expect = (probe[std::size_t(i)] - stats_before.mean[std::size_t(i)]) /
                              std::sqrt(stats_before.var[std::size_t(i)] + 1e-8);
        EXPECT_NEAR(z[std::size_t(i)], expect, 1e-12);
    }
    const auto far = agent.prepare({1e6, -1e6, 0.0}, false);
    EXPECT_EQ(far[0], SmallPendulum::obs_clip);
    EXPECT_EQ(far[1], -SmallPendulum::obs_clip);
    agent.stats_frozen = true;  // what evaluate() sets: even update = true changes nothing
    agent.prepare(probe, true);
    EXPECT_EQ(agent.obs_stats.count, stats_before.count);
}

// NormalizeReward: each reward divided by the running standard deviation of the discounted
// return (reset only by a termination), computed here the slow way, from all returns so far.
TEST(Normalization, RewardScalingMatchesGymnasiumsRule) {
    constexpr double gamma = 0.9, clip = 10.0;
    ppo::RewardScaler<2> scaler;
    ppo::Rng rng(8);
    std::array<double, 2> g{};
    std::vector<double> returns;  // every discounted return seen so far, both environments
    for (int t = 0; t < 300; ++t) {
        for (int e = 0; e < 2; ++e) {
            const double reward = rng.normal() * 3.0 - 1.0;
            const bool terminated = rng.uniform() < 0.05;  // a time limit is not passed: it never resets G
            g[std::size_t(e)] = g[std::size_t(e)] * gamma * (terminated ? 0.0 : 1.0) + reward;
            returns.push_back(g[std::size_t(e)]);
            const double prior = 1e-4, n = prior + double(returns.size());
            double sum = 0;
            for (double r : returns) sum += r;
            const double mean = sum / n;
            double m2 = prior * (1.0 + mean * mean);
            for (double r : returns) m2 += (r - mean) * (r - mean);
            const double expect = std::clamp(reward / std::sqrt(m2 / n + 1e-8), -clip, clip);
            EXPECT_NEAR(scaler.scale(e, reward, terminated, gamma, clip), expect, 1e-10 * std::max(1.0, std::abs(expect)))
                << "step " << t << " env " << e;
        }
    }
    // A reward far beyond the returns seen so far is clipped.
    ppo::RewardScaler<1> fresh;
    EXPECT_EQ(fresh.scale(0, 1e6, false, gamma, clip), clip);
}

}  // namespace
