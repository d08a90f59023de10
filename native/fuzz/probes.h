// SPDX-License-Identifier: GPL-3.0-or-later
// ABI contract probes: invalid arguments and unusual build options return a status with a
// message (never a crash), and a preset cancel flag either cancels cleanly or changes nothing.
#ifndef SIGHTLINE_FUZZ_PROBES_H
#define SIGHTLINE_FUZZ_PROBES_H

#include "fuzz_input.h"
#include "sightline_kd.h"

namespace fuzz {

void probe_invalid_arguments(const Case& c, const SlTree* tree);
void probe_cancel(const Case& c, const SlTree* tree);

}  // namespace fuzz

#endif
