// Internal, header-only, and only for the *_ipopt.cc files (it includes Ipopt's headers, which the public
// headers never do): what the Ipopt dual backend (solvers/backend_ipopt.cc) and the primal validation solves
// (validation/primal_ipopt.cc) share — a quiet application and the names of Ipopt's return statuses.
#pragma once

#include "IpIpoptApplication.hpp"
#include "IpJournalist.hpp"

#include <sstream>
#include <string>

#include "moeps/common/check.h"

namespace moeps::internal {

inline std::string IpoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status_" + std::to_string(static_cast<int>(s));
}

// An Ipopt application that prints nothing, whatever print_level is later set to: created without its
// console journal, with print_level 0, no option echo and no banner, the limited-memory quasi-Newton Hessian
// with `lbfgs_memory` pairs, and no bound relaxation (a bound is often where a domain ends, and a relaxed
// constraint bound would be met only to 1e-8). If error_log is given, Ipopt's error-level messages are
// written to it; it must outlive the application, whose journal keeps a pointer to it.
inline Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeQuietIpoptApplication(int lbfgs_memory,
                                                                          std::ostringstream* error_log = nullptr) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(/*create_console_out=*/false);
  if (error_log) {
    Ipopt::StreamJournal* journal = new Ipopt::StreamJournal("moeps_errors", Ipopt::J_ERROR);
    journal->SetOutputStream(error_log);
    app->Jnlst()->AddJournal(Ipopt::SmartPtr<Ipopt::Journal>(journal));
  }
  Ipopt::OptionsList& o = *app->Options();
  bool ok = true;
  ok &= o.SetIntegerValue("print_level", 0);
  ok &= o.SetStringValue("print_user_options", "no");
  ok &= o.SetStringValue("sb", "yes");
  ok &= o.SetStringValue("hessian_approximation", "limited-memory");
  ok &= o.SetIntegerValue("limited_memory_max_history", lbfgs_memory);
  ok &= o.SetNumericValue("bound_relax_factor", 0.0);
  MOEPS_CHECK(ok, "Ipopt refused a built-in option of the quiet application");
  return app;
}

}  // namespace moeps::internal
