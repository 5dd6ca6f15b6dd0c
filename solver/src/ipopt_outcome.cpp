#include "ipopt_outcome.hpp"

#include <sstream>

namespace armplan::detail {

const char* ipopt_status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "Internal_Error";
}

PlanStatus plan_status_of(Ipopt::ApplicationReturnStatus s, bool deadline_passed) {
  if (deadline_passed) return PlanStatus::time_limit;
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return PlanStatus::optimal;
    case Ipopt::Solved_To_Acceptable_Level:
      return PlanStatus::acceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return PlanStatus::infeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      return PlanStatus::iteration_limit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return PlanStatus::time_limit;
    default:
      return PlanStatus::numerical_failure;
  }
}

void describe_failure(PlanResult& r, const char* ipopt_status) {
  std::ostringstream msg;
  switch (r.status) {
    case PlanStatus::infeasible:
      msg << "no feasible plan: Ipopt reports the problem locally infeasible";
      break;
    case PlanStatus::iteration_limit:
      msg << "Ipopt did not converge within max_iterations";
      break;
    case PlanStatus::time_limit:
      msg << "the time limit passed before a plan was found";
      break;
    default:
      msg << "the solver failed (" << ipopt_status << ")";
      break;
  }
  if (r.violation) {
    msg << "; most violated constraint: " << r.violation->kind << " at step " << r.violation->step
        << ", index " << r.violation->index << ", by " << r.violation->amount;
  }
  r.message = msg.str();
}

}  // namespace armplan::detail
