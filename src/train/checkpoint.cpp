#include "pldm/train/checkpoint.h"

#include "pldm/common/hash.h"
#include "pldm/data/npz.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <random>

namespace pldm
{
namespace train
{
namespace
{
torch::Tensor stringTensor(const std::string& s)
{
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty())
    std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensorString(const torch::Tensor& t)
{
  const auto c = t.contiguous().to(torch::kCPU);
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), static_cast<size_t>(c.numel()));
}

/// FNV-1a over every named tensor's name and bytes, in order.
uint64_t checksum(const std::vector<std::pair<std::string, torch::Tensor>>& tensors)
{
  uint64_t h = kFnv1aOffset;
  for (const auto& kv : tensors)
  {
    h = fnv1a(h, kv.first.data(), kv.first.size());
    const auto c = kv.second.detach().contiguous().to(torch::kCPU);
    h = fnv1a(h, c.data_ptr(), static_cast<size_t>(c.numel()) * c.element_size());
  }
  return h;
}

std::vector<std::pair<std::string, torch::Tensor>> namedTensors(torch::nn::Module& m)
{
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : m.named_parameters())
    out.emplace_back(p.key(), p.value());
  for (const auto& b : m.named_buffers())
    out.emplace_back("buffer." + b.key(), b.value());
  return out;
}

void writeModule(torch::serialize::OutputArchive& ar, const std::vector<std::pair<std::string, torch::Tensor>>& t)
{
  for (const auto& kv : t)
    ar.write(kv.first, kv.second.detach());
}

void readModule(torch::serialize::InputArchive& ar, const std::vector<std::pair<std::string, torch::Tensor>>& t,
                const std::string& path, const std::string& part)
{
  torch::NoGradGuard ng;
  for (const auto& kv : t)
  {
    torch::Tensor v;
    if (!ar.try_read(kv.first, v))
      throw CheckpointError(fmt::format("{}: {} tensor '{}' is missing (architecture mismatch?)", path, part, kv.first));
    if (v.sizes() != kv.second.sizes())
      throw CheckpointError(fmt::format("{}: {} tensor '{}' has shape {} but the model expects {}", path, part,
                                        kv.first, fmt::join(v.sizes(), "x"), fmt::join(kv.second.sizes(), "x")));
    kv.second.copy_(v);
  }
}

torch::serialize::InputArchive openArchive(const std::string& path)
{
  if (!std::filesystem::exists(path))
    throw CheckpointError(fmt::format("{}: no such checkpoint file", path));
  if (std::filesystem::is_directory(path))
    throw CheckpointError(fmt::format("{}: a directory, not a checkpoint file (its checkpoint.pt?)", path));
  try
  {
    data::verifyZipArchive(path);
  }
  catch (const data::DataError& e)
  {
    // The zip reader names the file itself; say it once.
    std::string what = e.what();
    if (what.rfind(path + ": ", 0) == 0)
      what = what.substr(path.size() + 2);
    throw CheckpointError(fmt::format("{}: not a readable pldm checkpoint (truncated or corrupt?): {}", path, what));
  }
  torch::serialize::InputArchive ar;
  try
  {
    ar.load_from(path);
  }
  catch (const std::exception& e)
  {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw CheckpointError(fmt::format("{}: not a readable pldm checkpoint (truncated or corrupt?): {}", path, what));
  }
  return ar;
}

CheckpointMeta parseMeta(torch::serialize::InputArchive& ar, const std::string& path)
{
  torch::Tensor version, meta;
  if (!ar.try_read("format_version", version) || !ar.try_read("meta", meta))
    throw CheckpointError(fmt::format("{}: not a pldm checkpoint (no format_version/meta records)", path));
  const int v = static_cast<int>(version.item<int64_t>());
  if (v != kCheckpointFormatVersion)
    throw CheckpointError(fmt::format("{}: checkpoint format version {} is not supported by this build (it reads "
                                      "version {})", path, v, kCheckpointFormatVersion));
  nlohmann::json j;
  try
  {
    j = nlohmann::json::parse(tensorString(meta));
  }
  catch (const std::exception& e)
  {
    throw CheckpointError(fmt::format("{}: checkpoint metadata is corrupt: {}", path, e.what()));
  }
  CheckpointMeta m;
  try
  {
    m.format_version = v;
    m.step = j.at("step").get<int64_t>();
    m.total_steps = j.at("total_steps").get<int64_t>();
    m.config = j.at("config");
    m.normalizer = data::Normalizer::fromJson(j.at("normalizer"));
    m.losses = j.value("losses", nlohmann::json::object());
    m.env = j.value("env", "two_rooms");        // checkpoints from before there were other environments
    m.method = j.value("method", "pldm");       // and other methods
    m.weights_checksum = j.at("weights_checksum").get<std::string>();
  }
  catch (const std::exception& e)
  {
    throw CheckpointError(fmt::format("{}: checkpoint metadata is incomplete: {}", path, e.what()));
  }
  return m;
}
}  // namespace

std::vector<std::string> jsonDifferences(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix)
{
  std::vector<std::string> out;
  if (a.is_object() && b.is_object())
  {
    for (auto it = a.begin(); it != a.end(); ++it)
    {
      const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
      if (!b.contains(it.key()))
        out.push_back(key);
      else
      {
        auto sub = jsonDifferences(it.value(), b.at(it.key()), key);
        out.insert(out.end(), sub.begin(), sub.end());
      }
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key()))
        out.push_back(prefix.empty() ? it.key() : prefix + "." + it.key());
  }
  else if (a != b)
  {
    out.push_back(fmt::format("{} ({} vs {})", prefix, a.dump(), b.dump()));
  }
  return out;
}

void saveCheckpoint(const std::string& path, const CheckpointParts& parts, const CheckpointMeta& meta)
{
  namespace fs = std::filesystem;
  std::vector<std::pair<std::string, torch::Tensor>> checked;
  for (const auto& m : parts.modules)
    if (m.checked)
      for (auto& t : namedTensors(*m.module))
        checked.push_back(std::move(t));
  nlohmann::json j = {{"step", meta.step},
                      {"total_steps", meta.total_steps},
                      {"config", meta.config},
                      {"normalizer", meta.normalizer.toJson()},
                      {"losses", meta.losses},
                      {"env", meta.env},
                      {"method", meta.method},
                      {"weights_checksum", std::to_string(checksum(checked))}};
  torch::serialize::OutputArchive ar;
  ar.write("format_version", torch::tensor(static_cast<int64_t>(kCheckpointFormatVersion)));
  ar.write("meta", stringTensor(j.dump()));
  for (const auto& m : parts.modules)
  {
    torch::serialize::OutputArchive a;
    writeModule(a, namedTensors(*m.module));
    ar.write(m.name, a);
  }
  for (const auto& o : parts.optimizers)
  {
    torch::serialize::OutputArchive a;
    o.second->save(a);
    ar.write(o.first, a);
  }
  const fs::path final_path(path);
  if (final_path.has_parent_path())
    fs::create_directories(final_path.parent_path());
  std::random_device rd;
  const std::string tmp = fmt::format("{}.tmp-{}-{:x}", path, ::getpid(), rd());
  try
  {
    ar.save_to(tmp);
  }
  catch (const std::exception& e)
  {
    std::remove(tmp.c_str());
    throw CheckpointError(fmt::format("{}: writing the checkpoint failed: {}", path, e.what()));
  }
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd >= 0)
  {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  fs::rename(tmp, final_path, ec);
  if (ec)
  {
    std::remove(tmp.c_str());
    throw CheckpointError(fmt::format("{}: cannot move the checkpoint into place: {}", path, ec.message()));
  }
}

void saveCheckpoint(const std::string& path, model::WorldModel& model, model::JepaLoss* loss,
                    torch::optim::Optimizer* optimizer, const CheckpointMeta& meta)
{
  CheckpointParts parts;
  parts.modules.push_back({"model", model.get(), true});
  if (loss)
    parts.modules.push_back({"loss", loss->get(), false});
  if (optimizer)
    parts.optimizers.emplace_back("optimizer", optimizer);
  saveCheckpoint(path, parts, meta);
}

namespace
{
/// Reads `parts` from an opened checkpoint whose metadata is `meta` (see loadCheckpoint).
void readParts(torch::serialize::InputArchive& ar, const std::string& path, const CheckpointMeta& meta,
               const CheckpointParts& parts, bool optimizers)
{
  std::vector<std::pair<std::string, torch::Tensor>> checked;
  for (const auto& m : parts.modules)
  {
    torch::serialize::InputArchive a;
    if (!ar.try_read(m.name, a))
    {
      if (m.optional)
        continue;
      throw CheckpointError(fmt::format("{}: the checkpoint holds no `{}` weights", path, m.name));
    }
    const auto tensors = namedTensors(*m.module);
    readModule(a, tensors, path, m.name);
    if (m.checked)
      checked.insert(checked.end(), tensors.begin(), tensors.end());
  }
  if (std::to_string(checksum(checked)) != meta.weights_checksum)
    throw CheckpointError(fmt::format("{}: the weights do not match their checksum (corrupt file)", path));
  for (const auto& o : optimizers ? parts.optimizers : decltype(parts.optimizers)())
  {
    torch::serialize::InputArchive a;
    if (!ar.try_read(o.first, a))
      throw CheckpointError(fmt::format("{}: the checkpoint holds no `{}` state: it cannot be resumed", path, o.first));
    try
    {
      o.second->load(a);
    }
    catch (const std::exception& e)
    {
      throw CheckpointError(fmt::format("{}: the `{}` state does not match the networks: {}", path, o.first, e.what()));
    }
  }
}
}  // namespace

CheckpointMeta loadCheckpoint(const std::string& path, const CheckpointParts& parts, bool optimizers)
{
  auto ar = openArchive(path);
  CheckpointMeta meta = parseMeta(ar, path);
  readParts(ar, path, meta, parts, optimizers);
  return meta;
}

CheckpointMeta readCheckpointMeta(const std::string& path)
{
  auto ar = openArchive(path);
  return parseMeta(ar, path);
}

LoadedModel loadModel(const std::string& path)
{
  auto ar = openArchive(path);  // once: the metadata names the architecture, then its weights are read
  LoadedModel out;
  out.meta = parseMeta(ar, path);
  if (out.meta.method != "pldm")
    throw CheckpointError(fmt::format("{}: a checkpoint of method `{}`; this loader reads PLDM world models (load it "
                                      "through its method's registry entry)", path, out.meta.method));
  model::ModelConfig mc;
  try
  {
    mc = model::ModelConfig::fromJson(out.meta.config.at("model"));
  }
  catch (const std::exception& e)
  {
    throw CheckpointError(fmt::format("{}: the checkpoint's model config is unreadable: {}", path, e.what()));
  }
  out.model = model::makeWorldModel(mc);
  readParts(ar, path, out.meta, {{{"model", out.model.get(), true}}, {}}, false);
  out.model->eval();
  return out;
}

CheckpointMeta restoreTraining(const std::string& path, const model::ModelConfig& expected_model,
                               model::WorldModel& model, model::JepaLoss& loss, torch::optim::Optimizer& optimizer)
{
  auto ar = openArchive(path);
  const CheckpointMeta meta = parseMeta(ar, path);
  const auto diff = jsonDifferences(meta.config.at("model"), expected_model.toJson(), "model");
  if (!diff.empty())
    throw CheckpointError(fmt::format("{}: the checkpoint's architecture differs from the config: {}", path,
                                      fmt::join(diff, ", ")));
  // The IDM head is optional: exported models leave it out.
  CheckpointParts parts{{{"model", model.get(), true}, {"loss", loss.get(), false, true}}, {{"optimizer", &optimizer}}};
  readParts(ar, path, meta, parts, true);
  return meta;
}

}  // namespace train
}  // namespace pldm
