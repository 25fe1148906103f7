/// @file fuzz_checkpoint.cpp
/// Fuzzes checkpoint reading (src/train/checkpoint.cpp): readCheckpointMeta() and loadCheckpoint() into a tiny
/// network. Every refusal must be a pldm::train::CheckpointError; a c10::Error or nlohmann exception escaping
/// would reach a caller that only handles CheckpointError.
///
/// Limit: a checkpoint is a zip whose members are CRC-checked before torch reads them, so mutations mostly
/// exercise the zip and CRC checks; the seeds from make_corpus (valid checkpoints of this network, with and
/// without an optimiser) are what reach the metadata and tensor checks.

#include "fuzz_util.h"

#include "pldm/train/checkpoint.h"

#include <torch/torch.h>

#include <optional>
#include <string>

namespace
{
using pldm::train::CheckpointError;

/// The network make_corpus saves (tinyParts in make_corpus.cpp): one Linear(2, 2) "net" and its Adam state.
struct Tiny
{
  torch::nn::Linear net{2, 2};
  torch::optim::Adam adam{net->parameters(), torch::optim::AdamOptions(1e-3)};

  pldm::train::CheckpointParts parts()
  {
    pldm::train::CheckpointParts p;
    p.modules.push_back({"net", net.get(), true});
    p.optimizers.emplace_back("optimizer", &adam);
    return p;
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  static Tiny* tiny = [] {
    torch::set_num_threads(1);
    return new Tiny;  // never freed: one per process, reused by every input
  }();
  const std::string path = pldm_fuzz::writeTemp("checkpoint.pt", data, size);

  std::optional<pldm::train::CheckpointMeta> meta;
  pldm_fuzz::accepts<CheckpointError>([&] { meta.emplace(pldm::train::readCheckpointMeta(path)); });
  if (meta)
    PLDM_FUZZ_EXPECT(meta->format_version == pldm::train::kCheckpointFormatVersion);

  const auto parts = tiny->parts();
  for (bool optimizers : {false, true})
  {
    std::optional<pldm::train::CheckpointMeta> loaded;
    pldm_fuzz::accepts<CheckpointError>([&] { loaded.emplace(pldm::train::loadCheckpoint(path, parts, optimizers)); });
    // A file that loads has readable metadata, and the same.
    if (loaded)
      PLDM_FUZZ_EXPECT(meta && loaded->weights_checksum == meta->weights_checksum && loaded->step == meta->step);
  }
  return 0;
}
