// furrow decode: frames as JSON lines, counters on stderr.
#include <cstdio>
#include <cstring>

#include "commands.hpp"
#include "config_files.hpp"
#include "furrow/common/error.hpp"
#include "furrow/decoder/frame_decoder.hpp"

namespace furrow::app {

void register_decode(CLI::App& app) {
  auto* cmd = app.add_subcommand("decode", "Decode a byte stream into frames (one JSON object per line)");
  auto input = std::make_shared<std::string>();
  auto layout = std::make_shared<std::string>();
  auto stats = std::make_shared<bool>(false);
  cmd->add_option("INPUT", *input, "Recording, or - for stdin")->required();
  cmd->add_option("--layout", *layout, "Frame layout JSON (default: the collector's built-in frame)");
  cmd->add_flag("--stats", *stats, "Print the decoder's counters as JSON on stderr at the end");
  cmd->callback([=] {
    decoder::FrameDecoder dec(layout_or_default(*layout));
    std::FILE* f = *input == "-" ? stdin : std::fopen(input->c_str(), "rb");
    if (!f) throw Error(*input + ": cannot open: " + std::strerror(errno));
    std::vector<std::uint8_t> buf(64 * 1024);
    std::vector<decoder::Frame> frames;
    std::string line;
    auto print = [&] {
      for (const auto& fr : frames) {
        line = "{\"seq\":" + std::to_string(fr.seq) + ",\"clock_us\":" + std::to_string(fr.clock_us) +
               ",\"segment\":" + std::to_string(fr.segment) + ",\"counts\":[";
        for (std::size_t i = 0; i < fr.n_channels; ++i) {
          if (i) line += ',';
          char num[32];
          std::snprintf(num, sizeof num, "%.10g", fr.counts[i]);
          line += num;
        }
        line += "]}\n";
        std::fputs(line.c_str(), stdout);
      }
      frames.clear();
    };
    for (;;) {
      const std::size_t n = std::fread(buf.data(), 1, buf.size(), f);
      if (n == 0) break;
      dec.feed({buf.data(), n}, frames);
      print();
    }
    const bool err = std::ferror(f);
    if (f != stdin) std::fclose(f);
    dec.finish(frames);
    print();
    std::fflush(stdout);
    if (*stats) std::fprintf(stderr, "%s\n", dec.counters().to_json().dump().c_str());
    if (err) throw Error(*input + ": read error");
  });
}

}  // namespace furrow::app
