#pragma once
// File I/O helpers: whole-file reads with clear errors, atomic writes (temp + rename), JSON.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace mpcmpnet {

using Json = nlohmann::json;

std::string read_text_file(const std::string& path);
// Writes to "<path>.tmp.<pid>" then renames over path, so readers never see a partial file.
void write_file_atomic(const std::string& path, const std::string& contents);
Json read_json_file(const std::string& path);
// JSON text; errors (malformed, numbers out of range) are one line naming `where`.
Json parse_json(const std::string& text, const std::string& where);
// One JSON value per non-empty line; errors name the file and line.
std::vector<Json> read_jsonl_file(const std::string& path);
// The same from text; `path` names it in errors.
std::vector<Json> parse_jsonl(const std::string& text, const std::string& path);
std::string dump_jsonl(const std::vector<Json>& lines);

// Typed accessors that fail with "<where>: <key> …" instead of throwing nlohmann's messages.
const Json& require_key(const Json& j, const std::string& key, const std::string& where);
double require_finite_number(const Json& j, const std::string& what, const std::string& where);
std::vector<double> require_number_array(const Json& j, const std::string& what,
                                         const std::string& where, std::size_t expected_size);

}  // namespace mpcmpnet
