// Writes fuzz/corpus/result/: real pass results of the shape the study writes (short ones, so
// that mutations reach every part), a checkpoint, and the hostile files the tests build. Run
// once when the result layout changes, from a release build:
//   g++ -std=c++20 -O1 -I tests -I simlink/result/include -I store/include -I common/include \
//     -I analysis/include -I /usr/include/hdf5/serial fuzz/seeds/make_result_seeds.cpp \
//     build/release/simlink/result/libfurrow_sim_result.a build/release/store/libfurrow_h5.a \
//     build/release/analysis/libfurrow_analysis.a build/release/common/libfurrow_common.a \
//     -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5 -o /tmp/make_result_seeds && /tmp/make_result_seeds fuzz/corpus/result
#include <filesystem>
#include <fstream>

#include "support/pass_files.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  using namespace furrow::testing;
  valid_pass_result(220, 1.0, 4000, 60).write(dir / "valid-60.h5");
  valid_pass_result(180, 1.2, 2800, 200).write(dir / "valid-200.h5");
  write_valid_checkpoint((dir / "checkpoint.h5").string(), 1000);
  std::ofstream(dir / "outside.bin") << std::string(480, 'S');
  write_result_with_external_draft((dir / "external.h5").string(), "outside.bin", 60);
  std::filesystem::remove(dir / "outside.bin");
  write_result_declaring((dir / "declares.h5").string(), hsize_t(1) << 25);
  write_result_with_link((dir / "soft-link.h5").string(), false);
  return 0;
}
