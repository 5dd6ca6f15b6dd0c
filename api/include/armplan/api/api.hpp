#pragma once
// Everything of armplan's JSON contract layer.

#include "armplan/api/error.hpp"
#include "armplan/api/limits.hpp"
#include "armplan/api/plan_json.hpp"
#include "armplan/api/request.hpp"
#include "armplan/api/response.hpp"
