// checkpoints_test.cpp: saving and loading an agent (ppo.hpp appendix A).
//
// A checkpoint round-trips exactly (the observation statistics too), and every kind of damage is
// refused with its own status and message, leaving the agent as it was: missing, truncated,
// corrupted, not a checkpoint, another version, other network sizes, numbers that are not finite.
// A save writes a new file and renames it: it follows no link, never writes into the old file,
// leaves nothing behind, and fails where it cannot write.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

#include <sys/stat.h>  // mkfifo (POSIX), for the pipe case
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using helpers::bit_identical;
using helpers::OtherSizes;
using helpers::parameters;
using helpers::read_bytes;
using helpers::TempDir;
using helpers::TinyCartPole;
using helpers::TinyNormalized;
using helpers::train;
using helpers::write_bytes;

using NormAgent = ppo_test::Agent<TinyNormalized>;

bool same_agent(const NormAgent& a, const NormAgent& b) {
    return bit_identical(parameters(a), parameters(b)) &&
           std::memcmp(a.obs_stats.mean.data(), b.obs_stats.mean.data(), sizeof a.obs_stats.mean) == 0 &&
           std::memcmp(a.obs_stats.var.data(), b.obs_stats.var.data(), sizeof a.obs_stats.var) == 0 &&
           std::memcmp(&a.obs_stats.count, &b.obs_stats.count, sizeof a.obs_stats.count) == 0;
}

class Checkpoint : public TempDir {
protected:
    std::unique_ptr<NormAgent> trained;
    std::string good;  // a valid checkpoint of `trained`
    std::vector<char> good_bytes;
    void SetUp() override {
        TempDir::SetUp();
        trained = std::move(train<TinyNormalized>(5, 2048).agent);
        good = path("agent.ckpt");
        ASSERT_EQ(ppo::save_agent(*trained, good), "");
        good_bytes = read_bytes(good);
        ASSERT_GT(good_bytes.size(), 16u);
    }
    // Loads `file` into an agent that is not `trained`, expects `status`, and expects the agent
    // untouched. Returns the message.
    std::string expect_refused(const std::string& file, ppo::LoadStatus status) {
        NormAgent agent(77);
        agent.obs_stats.mean.fill(0.25);  // not the defaults, to see that nothing is overwritten
        agent.obs_stats.count = 3;
        const NormAgent before = agent;
        const ppo::LoadResult r = ppo::load_agent(agent, file);
        EXPECT_EQ(int(r.status), int(status)) << r.message;
        EXPECT_TRUE(same_agent(agent, before)) << "a failed load changed the agent";
        EXPECT_NE(r.message.find(file), std::string::npos) << "the message names the file: " << r.message;
        return r.message;
    }
    std::string damaged(const std::string& name, const std::vector<char>& bytes) {
        const std::string p = path(name);
        write_bytes(p, bytes);
        return p;
    }
    static constexpr std::size_t header = 16;  // magic, version, count
    std::size_t payload_start() const {
        std::uint32_t count = 0;
        std::memcpy(&count, good_bytes.data() + 12, 4);
        return header + 4 * std::size_t(count);
    }
};

// A checkpoint whose checksum is right but whose numbers cannot be used: refused, by name.
TEST_F(Checkpoint, NonFiniteOrImpossibleNumbersAreRefused) {
    const std::size_t params_at = payload_start();
    constexpr int P = NormAgent::Model::num_params, D = NormAgent::Model::obs_dim;
    auto with = [&](std::size_t double_index, double value) {
        std::vector<char> bytes = good_bytes;
        std::memcpy(bytes.data() + params_at + 8 * double_index, &value, 8);
        const std::uint64_t sum = ppo::fnv1a(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size() - 8);
        std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);  // a valid checksum over the bad number
        return bytes;
    };
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    EXPECT_NE(expect_refused(damaged("nan.ckpt", with(3, nan)), ppo::LoadStatus::Corrupted).find("parameter 3 is not finite"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("inf.ckpt", with(P - 1, -inf)), ppo::LoadStatus::Corrupted).find("not finite"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("mean.ckpt", with(P, nan)), ppo::LoadStatus::Corrupted).find("observation mean 0"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("var.ckpt", with(P + D + 1, -0.5)), ppo::LoadStatus::Corrupted).find("observation variance 1"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("count.ckpt", with(P + 2 * D, 0.0)), ppo::LoadStatus::Corrupted).find("count"), std::string::npos);
    // A header that claims an empty shape record: refused as too short, with nothing read (the
    // fuzzer once found a memcpy from a null pointer here).
    std::vector<char> empty_shape(good_bytes.begin(), good_bytes.begin() + 16);
    const std::uint32_t zero = 0;
    std::memcpy(empty_shape.data() + 12, &zero, 4);
    expect_refused(damaged("empty_shape.ckpt", empty_shape), ppo::LoadStatus::Truncated);
}

// The temporary a save writes is created exclusively under a name of its own: a link planted at
// the old fixed name PATH.tmp is not followed, and nothing but the checkpoint is left behind.
TEST_F(Checkpoint, SaveFollowsNoLinkAndLeavesNothingBehind) {
    const std::string precious = path("precious.txt");
    write_bytes(precious, {'k', 'e', 'e', 'p'});
    const std::string target = path("x.ckpt");
    fs::create_symlink(precious, target + ".tmp");
    ASSERT_EQ(ppo::save_agent(*trained, target), "");
    EXPECT_EQ(read_bytes(precious), (std::vector<char>{'k', 'e', 'e', 'p'}));
    EXPECT_EQ(read_bytes(target), good_bytes);
    int stray = 0;
    for (const auto& entry : fs::directory_iterator(dir))
        stray += entry.path().filename().string().find(".tmp-") != std::string::npos;
    EXPECT_EQ(stray, 0);
    // A device, a folder or a link as the output itself is refused, and left as it was.
    EXPECT_NE(ppo::save_agent(*trained, "/dev/null").find("not a regular file"), std::string::npos);
    EXPECT_NE(ppo::save_agent(*trained, dir.string()).find("not a regular file"), std::string::npos);
    EXPECT_NE(ppo::save_agent(*trained, target + ".tmp").find("not a regular file"), std::string::npos);
    EXPECT_EQ(read_bytes(precious), (std::vector<char>{'k', 'e', 'e', 'p'}));
}

// A save replaces the file by a rename of a new one, never by writing into the old one: a second
// name (a hard link) of the old checkpoint keeps the old bytes. Writing straight to the path would
// change them, and a crash halfway would leave half a file.
TEST_F(Checkpoint, SaveReplacesTheFileRatherThanWritingIntoIt) {
    const std::string second_name = path("second_name.ckpt");
    fs::create_hard_link(good, second_name);
    const NormAgent other(41);
    ASSERT_EQ(ppo::save_agent(other, good), "");
    EXPECT_EQ(read_bytes(second_name), good_bytes) << "the old file was written into";
    EXPECT_NE(read_bytes(good), good_bytes);
}

// Only a regular file is read: a device could be endless, a pipe would block.
TEST_F(Checkpoint, DevicesAndPipesAreNotRead) {
    if (fs::exists("/dev/zero")) expect_refused("/dev/zero", ppo::LoadStatus::NotACheckpoint);
    const std::string fifo = path("fifo");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    expect_refused(fifo, ppo::LoadStatus::NotACheckpoint);  // returns at once instead of blocking
}

TEST_F(Checkpoint, RoundTripIsExact) {
    ASSERT_GT(trained->obs_stats.count, 1.0);  // the statistics are not the defaults
    NormAgent loaded(123);  // another initialization
    ASSERT_FALSE(same_agent(loaded, *trained));
    const ppo::LoadResult r = ppo::load_agent(loaded, good);
    EXPECT_EQ(int(r.status), int(ppo::LoadStatus::Ok)) << r.message;
    EXPECT_EQ(r.message, "");
    EXPECT_TRUE(same_agent(loaded, *trained));
    // It plays exactly the same, normalization included.
    const ppo::EvalResult a = ppo::evaluate(*trained, 5, 2024);
    const ppo::EvalResult b = ppo::evaluate(loaded, 5, 2024);
    EXPECT_EQ(a.mean, b.mean);
    EXPECT_EQ(a.std, b.std);
    // Saving the loaded agent writes the same bytes.
    ASSERT_EQ(ppo::save_agent(loaded, path("again.ckpt")), "");
    EXPECT_EQ(read_bytes(path("again.ckpt")), good_bytes);
    // The layout is the documented one: magic, version 1, then the size accounts for the payload.
    EXPECT_EQ(std::memcmp(good_bytes.data(), "PPOCKPT\0", 8), 0);
    std::uint32_t version = 0;
    std::memcpy(&version, good_bytes.data() + 8, 4);
    EXPECT_EQ(version, ppo::checkpoint_version);
    EXPECT_EQ(good_bytes.size(), payload_start() + 8 * std::size_t(ppo::ModelOf<TinyNormalized>::num_params + 2 * 4 + 1) + 8);
}

TEST_F(Checkpoint, SaveLeavesNoTemporaryAndReplacesAnOldFile) {
    // Saving another agent over the file replaces it.
    const NormAgent other(31);
    ASSERT_EQ(ppo::save_agent(other, good), "");
    NormAgent loaded(32);
    ASSERT_EQ(int(ppo::load_agent(loaded, good).status), int(ppo::LoadStatus::Ok));
    EXPECT_TRUE(same_agent(loaded, other));
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename());
    EXPECT_EQ(files.size(), 1u) << "only agent.ckpt should be there";
}

TEST_F(Checkpoint, SaveToAnUnwritablePlaceFails) {
    const std::string missing_dir = path("no_such_dir/agent.ckpt");
    const std::string error = ppo::save_agent(*trained, missing_dir);
    EXPECT_NE(error, "");
    EXPECT_NE(error.find("no_such_dir"), std::string::npos) << error;
    EXPECT_FALSE(fs::exists(path("no_such_dir")));
    // A directory that is really a file (this fails even for root, unlike a read-only directory).
    const std::string under_file = good + "/agent.ckpt";
    EXPECT_NE(ppo::save_agent(*trained, under_file), "");
    EXPECT_EQ(read_bytes(good), good_bytes);  // the file in the way is untouched
}

// A read-only folder stops everyone but root. As root (as in CI), the save runs in a child process
// that has given up root for the user "nobody" (uid and gid 65534), so the case is tested there too.
TEST_F(Checkpoint, SaveIntoAReadOnlyFolderFails) {
    const fs::path ro = dir / "read_only";
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
    const std::string target = (ro / "agent.ckpt").string();
    if (geteuid() != 0) {
        const std::string error = ppo::save_agent(*trained, target);
        EXPECT_NE(error.find("Permission denied"), std::string::npos) << error;
    } else {
        const pid_t child = fork();
        ASSERT_GE(child, 0);
        if (child == 0) {  // exit codes: 0 refused with the system's reason, 1 saved, 2 could not drop root
            if (setgid(65534) != 0 || setuid(65534) != 0 || geteuid() == 0) _exit(2);
            const std::string error = ppo::save_agent(*trained, target);
            _exit(error.find("Permission denied") != std::string::npos ? 0 : 1);
        }
        int status = 0;
        ASSERT_EQ(waitpid(child, &status, 0), child);
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the save did not fail with 'Permission denied'; 2: could not become nobody";
    }
    EXPECT_TRUE(fs::is_empty(ro)) << "nothing may be left in the folder";
    fs::permissions(ro, fs::perms::owner_all);
}

TEST_F(Checkpoint, MissingFile) {
    const std::string m = expect_refused(path("does_not_exist.ckpt"), ppo::LoadStatus::Missing);
    EXPECT_NE(m.find("cannot open"), std::string::npos) << m;
}

TEST_F(Checkpoint, TruncatedFile) {
    const std::size_t n = good_bytes.size();
    for (std::size_t cut : {std::size_t(0), std::size_t(5), std::size_t(12), payload_start() - 2, payload_start() + 3, n / 2, n - 8, n - 1}) {
        SCOPED_TRACE("cut to " + std::to_string(cut) + " of " + std::to_string(n) + " bytes");
        const std::vector<char> bytes(good_bytes.begin(), good_bytes.begin() + std::ptrdiff_t(cut));
        const std::string m = expect_refused(damaged("cut.ckpt", bytes), ppo::LoadStatus::Truncated);
        EXPECT_NE(m.find("truncated"), std::string::npos) << m;
    }
}

TEST_F(Checkpoint, FlippedByteIsCorrupted) {
    const std::size_t start = payload_start(), n = good_bytes.size();
    std::vector<std::size_t> offsets{start, start + 1, n - 9, n - 1, n - 8};  // first and last payload bytes, the checksum
    for (std::size_t at = start + 7; at < n - 8; at += 97) offsets.push_back(at);
    for (std::size_t at : offsets) {
        SCOPED_TRACE("byte " + std::to_string(at));
        std::vector<char> bytes = good_bytes;
        bytes[at] = char(bytes[at] ^ 0x10);
        const std::string m = expect_refused(damaged("flipped.ckpt", bytes), ppo::LoadStatus::Corrupted);
        EXPECT_NE(m.find("checksum"), std::string::npos) << m;
    }
}

TEST_F(Checkpoint, TrailingBytesAreCorrupted) {
    std::vector<char> bytes = good_bytes;
    bytes.push_back('x');
    const std::string m = expect_refused(damaged("long.ckpt", bytes), ppo::LoadStatus::Corrupted);
    EXPECT_NE(m.find("too many"), std::string::npos) << m;
}

TEST_F(Checkpoint, TextFileIsNotACheckpoint) {
    const std::string text = path("notes.txt");
    std::ofstream(text) << "These are not the weights you are looking for.\n";
    const std::string m = expect_refused(text, ppo::LoadStatus::NotACheckpoint);
    EXPECT_NE(m.find("not a PPO checkpoint"), std::string::npos) << m;
}

TEST_F(Checkpoint, OtherVersion) {
    // Bytes 8..11 hold the version; the version is checked before the checksum, so the stale
    // checksum does not hide it.
    std::vector<char> bytes = good_bytes;
    const std::uint32_t version = ppo::checkpoint_version + 1;
    std::memcpy(bytes.data() + 8, &version, 4);
    const std::string m = expect_refused(damaged("v2.ckpt", bytes), ppo::LoadStatus::WrongVersion);
    EXPECT_NE(m.find("version " + std::to_string(version)), std::string::npos) << m;
}

TEST_F(Checkpoint, OtherNetworkSizes) {
    const ppo_test::Agent<OtherSizes> other(3);
    const std::string file = path("other.ckpt");
    ASSERT_EQ(ppo::save_agent(other, file), "");
    const std::string m = expect_refused(file, ppo::LoadStatus::OtherSizes);
    EXPECT_NE(m.find("other sizes"), std::string::npos) << m;
    // And the other way round: this configuration's file does not load into the other.
    ppo_test::Agent<OtherSizes> into(4);
    EXPECT_EQ(int(ppo::load_agent(into, good).status), int(ppo::LoadStatus::OtherSizes));
    // The same sizes with observation normalization switched off: the file is compatible.
    ppo_test::Agent<TinyCartPole> plain(6);
    EXPECT_EQ(int(ppo::load_agent(plain, good).status), int(ppo::LoadStatus::Ok));
    EXPECT_TRUE(bit_identical(parameters(plain), parameters(*trained)));
}

TEST_F(Checkpoint, EveryFailureHasItsOwnMessage) {
    std::vector<char> flipped = good_bytes;
    flipped[payload_start() + 20] ^= 1;
    std::vector<char> v9 = good_bytes;
    v9[8] = 9;
    const std::string text = path("t.txt");
    std::ofstream(text) << "plain text, long enough to hold a header\n";
    const ppo_test::Agent<OtherSizes> other(3);
    ASSERT_EQ(ppo::save_agent(other, path("o.ckpt")), "");
    const std::vector<std::string> messages{
        expect_refused(path("nope.ckpt"), ppo::LoadStatus::Missing),
        expect_refused(damaged("c.ckpt", std::vector<char>(good_bytes.begin(), good_bytes.begin() + 40)), ppo::LoadStatus::Truncated),
        expect_refused(damaged("f.ckpt", flipped), ppo::LoadStatus::Corrupted),
        expect_refused(text, ppo::LoadStatus::NotACheckpoint),
        expect_refused(damaged("v.ckpt", v9), ppo::LoadStatus::WrongVersion),
        expect_refused(path("o.ckpt"), ppo::LoadStatus::OtherSizes),
    };
    for (std::size_t i = 0; i < messages.size(); ++i)
        for (std::size_t j = i + 1; j < messages.size(); ++j) EXPECT_NE(messages[i], messages[j]);
}

}  // namespace
