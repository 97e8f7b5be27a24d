// Decode throughput of the PD0 reader on the real LADCP down-looker file,
// against plainly reading the same file from disk into memory.
//   build/compasscal_benchmarks --benchmark_filter=Pd0
// Counters: bytes_per_second (file bytes) and items_per_second (ensembles).
// The file is found at <source dir>/../shared/data/ladcp/WS1501_004_01m.000
// (source dir taken from this file's path) or at $COMPASSCAL_PD0_BENCH_FILE.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "compasscal/io/pd0_reader.h"

namespace {

std::string benchFile() {
  if (const char* env = std::getenv("COMPASSCAL_PD0_BENCH_FILE")) return env;
  std::string here = __FILE__;  // <src>/benchmarks/bench_pd0.cpp
  const std::size_t cut = here.rfind("/benchmarks/");
  const std::string src = cut == std::string::npos ? std::string(".") : here.substr(0, cut);
  return src + "/../shared/data/ladcp/WS1501_004_01m.000";
}

// Plain read of a whole file: size, then one read() (what readPd0File does
// before decoding).
std::vector<char> readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return {};
  const std::streamoff n = in.tellg();
  if (n <= 0) return {};
  std::vector<char> b(static_cast<std::size_t>(n));
  in.seekg(0);
  in.read(b.data(), n);
  b.resize(static_cast<std::size_t>(in.gcount()));
  return b;
}

/// Size and ensemble count of the benchmark file; false (state skipped with
/// the reason) when it cannot be read or decoded.
bool prepare(benchmark::State& state, const std::string& path, std::size_t* size,
             std::size_t* ensembles) {
  *size = readAll(path).size();
  if (*size == 0) {
    state.SkipWithError(("cannot read " + path).c_str());
    return false;
  }
  try {
    *ensembles = compasscal::readPd0File(path).ensembles.size();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return false;
  }
  return true;
}

void BM_Pd0ReadFileIntoMemory(benchmark::State& state) {
  const std::string path = benchFile();
  std::size_t size = 0, ensembles = 0;
  if (!prepare(state, path, &size, &ensembles)) return;
  for (auto _ : state) {
    std::vector<char> b = readAll(path);
    benchmark::DoNotOptimize(b.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * size));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * ensembles));
}
BENCHMARK(BM_Pd0ReadFileIntoMemory)->Unit(benchmark::kMillisecond);

void BM_Pd0DecodeFile(benchmark::State& state) {
  const std::string path = benchFile();
  std::size_t size = 0, ensembles = 0;
  if (!prepare(state, path, &size, &ensembles)) return;
  for (auto _ : state) {
    compasscal::Pd0File f = compasscal::readPd0File(path);
    benchmark::DoNotOptimize(f.ensembles.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * size));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * ensembles));
}
BENCHMARK(BM_Pd0DecodeFile)->Unit(benchmark::kMillisecond);

}  // namespace
