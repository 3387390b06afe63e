// libFuzzer target: SvslConfig::ApplyText, the parser of config files (`--config FILE`, config.txt, the
// config block of a checkpoint). Properties beyond "no crash": an accepted text serialises to a config that
// reads back to the same serialisation (config.txt reproduces the run), and validation answers without
// throwing anything but std::invalid_argument.
#include <stdexcept>
#include <string>

#include "fuzz_util.h"
#include "moeps/objectives/svsl/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = moeps_fuzz::AsText(data, size);
  moeps::SvslConfig config;
  moeps::SvslRunSettings run;  // seed, threads, checkpoint_every lines go here
  if (!moeps_fuzz::Accepts([&] { config.ApplyText(text, "fuzz", &run); })) return 0;

  const std::string serialized = config.Serialize();
  moeps::SvslConfig again;
  try {
    again.ApplyText(serialized, "serialized");
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, std::string("an accepted config does not read back: ") + e.what());
  }
  FUZZ_CHECK(again.Serialize() == serialized,
             "config round trip changed the text:\n" + serialized + "---\n" + again.Serialize());

  std::string why;
  const bool valid = config.IsValid(&why);
  FUZZ_CHECK(valid || !why.empty(), "IsValid false without a reason");
  moeps_fuzz::Accepts([&] { config.Validate(); });
  if (valid) (void)config.total_iterations();
  return 0;
}
