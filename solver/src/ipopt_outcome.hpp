#pragma once
// What an Ipopt solve's outcome means for a plan: its name in responses, the plan status it maps
// to, and the sentence a failed plan carries.

#include <IpIpoptApplication.hpp>

#include "armplan/solver/result.hpp"

namespace armplan::detail {

const char* ipopt_status_name(Ipopt::ApplicationReturnStatus s);
PlanStatus plan_status_of(Ipopt::ApplicationReturnStatus s, bool deadline_passed);
// Sets r.message from r.status and r.violation.
void describe_failure(PlanResult& r, const char* ipopt_status);

}  // namespace armplan::detail
