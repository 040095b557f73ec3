// mpcmpnet export: a shipped or trained model (model.json + weights.pt) as one TorchScript
// module (encode, generate, score) that --model loads back, e.g. for use from Python.
#include "commands.hpp"
#ifdef MPCMPNET_HAVE_NN
#include <cstdio>
#include <filesystem>

#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/planning/planning.hpp"

namespace mpcmpnet::cli {

namespace {

void register_export(CLI::App& app) {
  auto* c = app.add_subcommand(
      "export", "Write a model as a TorchScript module (encode, generate, score) for --model");
  static std::string model, out, system;
  c->add_option("--model", model, "model folder (models/<system>)")->required();
  c->add_option("--out", out, "TorchScript file to write (.pt)")->required();
  c->add_option("--system", system, "its system (default: the model's own)");
  c->callback([] {
    std::string s = system;
    if (s.empty() && std::filesystem::is_directory(model))
      s = read_json_file(model + "/model.json").value("system", std::string());
    if (s.empty()) fail("--system", "required: " + model + " names no system");
    NeuralModels::load(resolve_model_path(s, model), s).export_torchscript(out, -1, true);
    std::printf("wrote %s (TorchScript: encode, generate, score); plan with --model %s\n",
                out.c_str(), out.c_str());
  });
}

const Registrar registrar(112, register_export);

}  // namespace

}  // namespace mpcmpnet::cli
#endif
