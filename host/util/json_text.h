// handsynth: JSON text written by hand for the hot path (manifest records, control nets): many
// small records, where a DOM would allocate per value. Numbers are the shortest decimal that
// reads back to the same float / double.
#pragma once

#include <string>

namespace hs {

void appendFloat(std::string& out, float v);
void appendDouble(std::string& out, double v);
// [v0,v1,...] of n floats.
void appendFloats(std::string& out, const float* v, int n);
// A JSON string literal: quotes, backslashes and control characters escaped.
void appendJsonString(std::string& out, const std::string& s);
// "key": (the key is a plain identifier, not escaped).
void appendKey(std::string& out, const char* key);

} // namespace hs
