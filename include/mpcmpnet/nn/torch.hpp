#pragma once
// libtorch's side of the networks (mpcmpnet::torch): training (nn/train.hpp), randomly
// initialised models, libtorch weights (weights.pt), TorchScript modules and export. Planning
// needs none of it (nn/models.hpp computes the networks without libtorch).
namespace mpcmpnet {

// Lets NeuralModels::load read TorchScript modules and weights.pt folders, and
// set_fast_inference(false) run libtorch, in this program. Linking anything of mpcmpnet::torch
// does the same; a program that uses nothing else of it calls this once.
void enable_libtorch_models();

// libtorch threads: intra-op threads and OpenBLAS threads (1 avoids oversubscription).
void set_torch_threads(int intra_op_threads);

}  // namespace mpcmpnet
