// The main() of a fuzz target built without libFuzzer: it replays every file of the folders (or
// the files) it is given through LLVMFuzzerTestOneInput, so CTest can replay a corpus with any
// compiler. With libFuzzer (-DPPO_LIBFUZZER), libFuzzer brings its own main().
#pragma once
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

#ifndef PPO_LIBFUZZER
// Without libFuzzer: replay every file of the folders (or files) given, and say how many.
int main(int argc, char** argv) {
    int replayed = 0;
    for (int a = 1; a < argc; ++a) {
        std::vector<std::filesystem::path> files;
        if (std::filesystem::is_directory(argv[a])) {
            for (const auto& entry : std::filesystem::directory_iterator(argv[a]))
                if (entry.is_regular_file()) files.push_back(entry.path());
        } else {
            files.emplace_back(argv[a]);
        }
        for (const auto& f : files) {
            std::FILE* in = std::fopen(f.string().c_str(), "rb");
            if (!in) { std::fprintf(stderr, "cannot read %s\n", f.string().c_str()); return 1; }
            std::vector<std::uint8_t> bytes;
            for (int c; (c = std::fgetc(in)) != EOF;) bytes.push_back(std::uint8_t(c));
            std::fclose(in);
            LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
            ++replayed;
        }
    }
    std::printf("replayed %d inputs: none crashed\n", replayed);
    return replayed > 0 ? 0 : 1;
}
#endif
