#pragma once
/// @file pldm_learner.h
/// PLDM's training as a Learner: a JEPA world model (encoder + predictor) and its loss (VICReg, time similarity,
/// IDM) under one Adam with coupled weight decay (docs/models.md).

#include "pldm/train/learner.h"
#include "pldm/train/trainer.h"

#include <memory>

namespace pldm
{
namespace methods
{
/// Reads PLDM's sections of a training config (model, loss, probe) and checks them against the environment.
void readPldmTraining(const ConfigNode& root, train::TrainConfig& cfg);

/// The world model, its loss and the optimiser, built in this order from torch's seed run.seed (the parameter
/// initialisation depends on it).
std::unique_ptr<train::Learner> makePldmLearner(const train::TrainConfig& cfg, train::TrainingDataSource& data);

}  // namespace methods
}  // namespace pldm
