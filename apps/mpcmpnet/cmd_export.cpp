// mpcmpnet export: a model as one TorchScript module (encode, generate, score) that --model
// loads back, e.g. for use from Python; or (--format folder) any model libtorch reads — a
// weights.pt folder, an exported module — as a model folder with torch-free weights.
#include "commands.hpp"
#ifdef MPCMPNET_HAVE_NN
#include <cstdio>
#include <filesystem>

#include "mpcmpnet/nn/models.hpp"
#include "mpcmpnet/nn/torch.hpp"
#include "mpcmpnet/planning/planning.hpp"

namespace mpcmpnet::cli {

namespace {

void register_export(CLI::App& app) {
  enable_libtorch_models();
  auto* c = app.add_subcommand(
      "export", "Write a model as a TorchScript module, or a libtorch model as a model folder");
  static std::string model, out, system, format = "torchscript";
  c->add_option("--model", model, "model folder (models/<system>) or TorchScript file")->required();
  c->add_option("--out", out, "file to write (.pt), or the folder for --format folder")->required();
  c->add_option("--system", system, "its system (default: the model's own)");
  c->add_option("--format", format,
                "torchscript (one module: encode, generate, score) | folder (model.json + "
                "weights.safetensors, which planning reads without libtorch)")
      ->capture_default_str();
  c->callback([] {
    if (format != "torchscript" && format != "folder")
      fail("--format", "must be torchscript or folder (got '" + format + "')");
    std::string s = system;
    if (s.empty() && std::filesystem::is_directory(model))
      s = read_json_file(model + "/model.json").value("system", std::string());
    if (s.empty()) fail("--system", "required: " + model + " names no system");
    const NeuralModels m = NeuralModels::load(resolve_model_path(s, model), s);
    if (format == "folder") {
      m.save(out);
      std::printf("wrote %s/{model.json,%s}; plan with --model %s\n", out.c_str(), kWeightsFile,
                  out.c_str());
      return;
    }
    m.export_torchscript(out, -1, true);
    std::printf("wrote %s (TorchScript: encode, generate, score); plan with --model %s\n",
                out.c_str(), out.c_str());
  });
}

const Registrar registrar(112, register_export);

}  // namespace

}  // namespace mpcmpnet::cli
#endif
