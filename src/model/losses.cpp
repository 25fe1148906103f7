#include "pldm/model/losses.h"

#include <fmt/format.h>

namespace pldm
{
namespace model
{
namespace nn = torch::nn;

const Params<LossConfig>& LossConfig::params()
{
  using C = LossConfig;
  static const auto table =
      Params<C>()
          .add("sim", &C::sim, 1.0, 0.0, 1e4, "prediction similarity")
          .add("std", &C::std, 3.9843, 0.0, 1e4, "VICReg variance (alpha)")
          .add("cov", &C::cov, 6.9238, 0.0, 1e4, "VICReg covariance (beta)")
          .add("std_t", &C::std_t, 0.24535, 0.0, 1e4, "variance over time within a trajectory")
          .add("cov_t", &C::cov_t, 0.0, 0.0, 1e4, "covariance over time (off in every paper config)")
          .add("sim_t", &C::sim_t, 0.74242, 0.0, 1e4, "time similarity (delta)")
          .add("idm", &C::idm, 1.072, 0.0, 1e4, "inverse dynamics (omega)")
          .add("propio", &C::propio, 0.0, 0.0, 1e4, "the maze: predicted vs encoded proprio planes")
          .add("var_cov_all_steps", &C::var_cov_all_steps, false,
               "reference: variance and covariance on the t = 0 encodings only; paper (true): at every t")
          .add("idm_trained", &C::idm_trained, false,
               "reference: the IDM head stays at its random init (never in the optimizer); paper (true): trained")
          .add("reduction", &C::reduction, "mean", {"mean", "sum"},
               "reference: means over time and ensemble members; paper: sums")
          .add("vicreg_channels", &C::vicreg_channels, -1, -1, 100000,
               "leading latent channels the VICReg terms see (-1 = all; the maze: 16 obs channels; the Ant: 256 xy "
               "dims)")
          .add("idm_channels", &C::idm_channels, -1, -1, 100000,
               "leading latent channels the inverse-dynamics head sees (-1 = all, the reference; ours for the maze: "
               "the observation channels, so that the action is read from how the agent moved in the image)")
          .add("propio_channels", &C::propio_channels, -1, -1, 100000,
               "channels after the VICReg ones that the propio term compares (-1 = all, the reference; ours for "
               "maze_glimpse: the velocity only)")
          .add("idm_hidden", &C::idm_hidden, 512, 8, 8192, "hidden width of the inverse-dynamics head");
  return table;
}

LossConfig LossConfig::fromConfig(const ConfigNode& n)
{
  const LossConfig c = params().make(n);
  if (c.vicreg_channels == 0)
    n.fail("vicreg_channels", "= 0: use -1 for all channels");
  if (c.idm_channels == 0)
    n.fail("idm_channels", "= 0: use -1 for all channels, or set loss.idm to 0 to drop the term");
  if (c.propio_channels == 0)
    n.fail("propio_channels", "= 0: use -1 for all channels, or set loss.propio to 0 to drop the term");
  return c;
}

nlohmann::json LossConfig::toJson() const
{
  nlohmann::json j = params().toJson(*this);
  if (propio_channels == -1)  // written only when set, so that every earlier config keeps its JSON and hash
    j.erase("propio_channels");
  return j;
}

torch::Tensor varianceLoss(const torch::Tensor& x)
{
  const auto xc = x - x.mean(0, true);
  const auto var = xc.pow(2).sum(0) / (x.size(0) - 1);
  return torch::relu(1.0 - torch::sqrt(var + 1e-4)).mean();
}

torch::Tensor covarianceLoss(const torch::Tensor& x)
{
  const int64_t n = x.size(0), d = x.size(1);
  const auto xc = x - x.mean(0, true);
  const auto diag = xc.pow(2).sum(0) / (n - 1);
  torch::Tensor frob2;  // ||C||_F^2
  if (d > n)
  {
    const auto g = torch::mm(xc, xc.t());  // ||Xc^T Xc||_F = ||Xc Xc^T||_F
    frob2 = g.pow(2).sum() / static_cast<double>((n - 1) * (n - 1));
  }
  else
  {
    const auto c = torch::mm(xc.t(), xc) / static_cast<double>(n - 1);
    frob2 = c.pow(2).sum();
  }
  return (frob2 - diag.pow(2).sum()) / static_cast<double>(d * (d - 1));
}

JepaLossImpl::JepaLossImpl(const LossConfig& config, std::vector<int64_t> latent_shape, int action_dim)
  : config_(config), latent_shape_(std::move(latent_shape))
{
  spatial_ = latent_shape_.size() == 3;
  vicreg_channels_ = config_.vicreg_channels < 0 ? latent_shape_[0] : config_.vicreg_channels;
  if (vicreg_channels_ > latent_shape_[0])
    throw ConfigError(fmt::format("loss.vicreg_channels = {} exceeds the latent's {} channels", vicreg_channels_,
                                  latent_shape_[0]));
  idm_channels_ = config_.idm_channels < 0 ? latent_shape_[0] : config_.idm_channels;
  if (idm_channels_ > latent_shape_[0])
    throw ConfigError(fmt::format("loss.idm_channels = {} exceeds the latent's {} channels", idm_channels_,
                                  latent_shape_[0]));
  const int64_t after = latent_shape_[0] - vicreg_channels_;
  propio_channels_ = config_.propio_channels < 0 ? after : config_.propio_channels;
  if (propio_channels_ > after)
    throw ConfigError(fmt::format("loss.propio_channels = {} exceeds the {} channels after the {} VICReg ones",
                                  propio_channels_, after, vicreg_channels_));
  if (spatial_)
  {
    // Reference conv IDM head on concat(z_t, z_{t+1}); the flatten size follows from two 2x poolings.
    const int64_t c = 2 * idm_channels_;
    const int64_t side = latent_shape_[1] / 2 / 2;
    idm_ = nn::Sequential(nn::Conv2d(nn::Conv2dOptions(c, 32, 3).padding(1)), nn::GroupNorm(8, 32),
                          nn::Functional(torch::relu), nn::MaxPool2d(2),
                          nn::Conv2d(nn::Conv2dOptions(32, 32, 3).padding(1)), nn::GroupNorm(8, 32),
                          nn::Functional(torch::relu), nn::MaxPool2d(2),
                          nn::Conv2d(nn::Conv2dOptions(32, 32, 3).padding(1)), nn::GroupNorm(8, 32),
                          nn::Functional(torch::relu), nn::Flatten(), nn::Linear(32 * side * side, action_dim));
  }
  else
  {
    idm_ = nn::Sequential(nn::Linear(2 * idm_channels_, config_.idm_hidden), nn::Functional(torch::relu),
                          nn::Linear(config_.idm_hidden, action_dim));
  }
  register_module("idm", idm_);
  if (!config_.idm_trained)
    for (auto& p : idm_->parameters())
      p.set_requires_grad(false);
}

std::vector<torch::Tensor> JepaLossImpl::trainableParameters()
{
  return config_.idm_trained ? idm_->parameters() : std::vector<torch::Tensor>{};
}

torch::Tensor JepaLossImpl::vicregPart(const torch::Tensor& z) const
{
  // z is [..., C, ...] with the channel dim right after the leading batch-like dims.
  const int64_t lead = z.dim() - static_cast<int64_t>(latent_shape_.size());
  auto part = vicreg_channels_ == latent_shape_[0] ? z : z.narrow(lead, 0, vicreg_channels_);
  return part.flatten(lead);
}

torch::Tensor JepaLossImpl::idmPredict(const torch::Tensor& z0, const torch::Tensor& z1)
{
  // z0, z1: [T-1, B, latent...] -> [T-1, B, A]
  const int64_t t = z0.size(0), b = z0.size(1);
  auto in = torch::cat({z0.narrow(2, 0, idm_channels_), z1.narrow(2, 0, idm_channels_)}, 2).flatten(0, 1);
  return idm_->forward(in).view({t, b, -1});
}

LossOutput JepaLossImpl::forward(const torch::Tensor& z, const torch::Tensor& zhat, const torch::Tensor& actions)
{
  const int64_t T = z.size(0);
  const int64_t K = zhat.size(0);
  const bool sum = config_.reduction == "sum";
  LossOutput out;
  auto add = [&](const char* name, double coeff, const torch::Tensor& v) {
    out.terms.emplace_back(name, v.detach());
    if (coeff != 0.0)
      out.total = out.total.defined() ? out.total + coeff * v : coeff * v;
  };
  const auto zv = vicregPart(z);  // [T, B, D]
  // An action-chunked predictor (model.action_chunk = c) predicts every c-th frame: zhat has (T - 1) / c + 1 rows,
  // and its targets are the encodings of frames 0, c, 2c, ...
  const int64_t P = zhat.size(1);
  if (P < 2 || (T - 1) % (P - 1) != 0)
    throw std::invalid_argument(fmt::format("JepaLoss: {} predicted steps do not divide {} encoded frames' {} steps",
                                            P - 1, T, T - 1));
  const int64_t chunk = (T - 1) / (P - 1);
  const auto zv_pred = chunk == 1 ? zv : zv.slice(0, 0, T, chunk);  // [P, B, D]

  // Prediction similarity over t >= 1 (mean over members, time, batch and dims; "sum" sums time and members).
  {
    const auto pv = vicregPart(zhat);  // [K, P, B, D]
    auto err = (pv.narrow(1, 1, P - 1) - zv_pred.narrow(0, 1, P - 1).unsqueeze(0)).pow(2);
    add("sim", config_.sim, sum ? err.mean({2, 3}).sum() : err.mean());
  }
  // Variance and covariance across the batch: at t = 0 (reference) or at every t (paper).
  {
    torch::Tensor v, c;
    const int64_t steps = config_.var_cov_all_steps ? T : 1;
    for (int64_t t = 0; t < steps; ++t)
    {
      const auto vt = varianceLoss(zv[t]);
      const auto ct = covarianceLoss(zv[t]);
      v = v.defined() ? v + vt : vt;
      c = c.defined() ? c + ct : ct;
    }
    if (!sum)
    {
      v = v / static_cast<double>(steps);
      c = c / static_cast<double>(steps);
    }
    add("std", config_.std, v);
    add("cov", config_.cov, c);
  }
  // Variance (and covariance) over time within each trajectory, on the encodings of t >= 1.
  if (T > 2)
  {
    const auto zt = zv.narrow(0, 1, T - 1).transpose(0, 1);  // [B, T-1, D]
    const auto zc = zt - zt.mean(1, true);
    const auto var = zc.pow(2).sum(1) / static_cast<double>(T - 2);
    add("std_t", config_.std_t, torch::relu(1.0 - torch::sqrt(var + 1e-4)).mean());
    if (config_.cov_t != 0.0)
    {
      torch::Tensor ct;
      for (int64_t b = 0; b < zt.size(0); ++b)
      {
        const auto v = covarianceLoss(zt[b]);
        ct = ct.defined() ? ct + v : v;
      }
      add("cov_t", config_.cov_t, ct / static_cast<double>(zt.size(0)));
    }
  }
  // Time-similarity of consecutive encodings.
  add("sim_t", config_.sim_t, (zv.narrow(0, 1, T - 1) - zv.narrow(0, 0, T - 1)).pow(2).mean());
  // Inverse dynamics from consecutive encodings to the normalised action.
  if (config_.idm != 0.0)
  {
    const auto pred = idmPredict(z.narrow(0, 0, T - 1), z.narrow(0, 1, T - 1));
    add("idm", config_.idm, (pred - actions).pow(2).mean());
  }
  // Maze: the proprio planes of predictions against the encoded ones.
  if (config_.propio != 0.0 && vicreg_channels_ < latent_shape_[0])
  {
    const int64_t lead = 2;
    const int64_t rest = propio_channels_;
    const auto enc = z.narrow(lead, vicreg_channels_, rest).slice(0, chunk, T, chunk);
    const auto pred = zhat.narrow(lead + 1, vicreg_channels_, rest).narrow(1, 1, P - 1);
    add("propio", config_.propio, (pred - enc.unsqueeze(0)).pow(2).mean());
  }
  (void)K;
  out.terms.insert(out.terms.begin(), {"total", out.total.detach()});
  return out;
}

}  // namespace model
}  // namespace pldm
