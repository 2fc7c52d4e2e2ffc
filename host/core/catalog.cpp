// The plugins and describe commands: what the loader finds, and a plugin's
// or a host table's parameters.
#include "core/catalog.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/config.hpp"
#include "core/errors.hpp"
#include "core/params.hpp"
#include "core/text.hpp"

namespace vmfer::host {

namespace {

/// "a, b" of a descriptor's id list, "" when empty.
std::string feature_list(const char *const *ids, uint32_t count) {
  std::string out;
  for (uint32_t i = 0; i < count; ++i)
    out += (i ? ", " : "") + std::string(ids[i]);
  return out;
}

void print_params(const vmfer_param_desc_t *params, uint32_t count) {
  if (count == 0) {
    std::printf("  no parameters\n");
    return;
  }
  // Columns as wide as their longest entry.
  std::size_t wn = 9, wt = 4, wd = 7;  // "parameter", "type", "default"
  for (uint32_t i = 0; i < count; ++i) {
    wn = std::max(wn, std::strlen(params[i].name));
    wt = std::max(wt, describe_type(params[i]).size());
    wd = std::max(wd, describe_default(params[i]).size());
  }
  const auto row = [&](const std::string &n, const std::string &t,
                       const std::string &d, const char *doc) {
    std::printf("  %-*s  %-*s  %-*s  %s\n", int(wn), n.c_str(), int(wt),
                t.c_str(), int(wd), d.c_str(), doc);
  };
  row("parameter", "type", "default", "doc");
  for (uint32_t i = 0; i < count; ++i)
    row(params[i].name, describe_type(params[i]), describe_default(params[i]),
        params[i].doc);
}

}  // namespace

void print_refusals(const PluginSet &plugins) {
  for (const auto &r : plugins.refusals())
    std::fprintf(stderr, "vmfer: refused %s\n", r.c_str());
}

int plugins_command(const std::vector<std::string> &paths) {
  PluginSet plugins;
  plugins.discover(paths);
  print_refusals(plugins);
  for (Kind kind : {Kind::Env, Kind::Algorithm, Kind::Sampler})
    for (const Plugin *p : plugins.of_kind(kind)) {
      std::printf("%-10s %-20s %-8s %s\n", kind_name(kind), p->id.c_str(),
                  p->desc->version, p->library->path.c_str());
      const std::string offers =
          feature_list(p->desc->offers, p->desc->offer_count);
      const std::string needs =
          feature_list(p->desc->needs, p->desc->need_count);
      if (!offers.empty()) std::printf("%-31s offers %s\n", "", offers.c_str());
      if (!needs.empty()) std::printf("%-31s needs  %s\n", "", needs.c_str());
    }
  // Where plugins come from, in the order they are searched.
  const std::string user = PluginSet::user_dir();
  std::error_code ec;
  std::printf("\nfolders: %s (built in)", PluginSet::builtin_dir().c_str());
  if (!user.empty())
    std::printf(", %s (per user%s)", user.c_str(),
                std::filesystem::is_directory(user, ec) ? "" : ", absent");
  std::printf(", then plugin_paths, --path and VMFER_PLUGIN_PATH\n");
  return 0;
}

int describe_command(const std::string &id,
                     const std::vector<std::string> &paths) {
  // The host's own tables.
  for (const auto &[name, schema] :
       {std::pair<const char *, const std::vector<vmfer_param_desc_t> *>{
            "run", &run_schema()},
        {"replay", &replay_schema()}}) {
    if (id != name) continue;
    std::printf("host table [%s]\n\n", name);
    print_params(schema->data(), uint32_t(schema->size()));
    std::printf(
        "\nThese defaults apply to every configuration, the built-in one "
        "included;\nthe built-in default (vmfer train without CONFIG) sets "
        "only the plugins:\nenv = pendulum, algorithm = td3, critic_sampler = "
        "uniform,\nactor_sampler = vmf-uncertainty (configs/default.toml).\n");
    return 0;
  }
  PluginSet plugins;
  plugins.discover(paths);
  print_refusals(plugins);
  const Plugin *found = nullptr;
  std::vector<std::string> all = {"run", "replay"};
  for (const auto &p : plugins.plugins()) {
    all.push_back(p.id);
    if (p.id == id) found = &p;
  }
  if (!found)
    throw ConfigError("no plugin '" + id + "'" + did_you_mean(id, all) +
                      "; available: " + join(all, ", "));
  const vmfer_plugin_desc_t *d = found->desc;
  std::printf("%s %s (%s) %s\n  %s\n  library: %s\n\n", kind_name(found->kind),
              d->id, d->name, d->version, d->description,
              found->library->path.c_str());
  const std::string offers = feature_list(d->offers, d->offer_count);
  const std::string needs = feature_list(d->needs, d->need_count);
  std::printf("  offers: %s\n  needs:  %s\n\n",
              offers.empty() ? "nothing" : offers.c_str(),
              needs.empty() ? "nothing" : needs.c_str());
  print_params(d->params, d->param_count);
  return 0;
}

}  // namespace vmfer::host
