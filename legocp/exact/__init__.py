"""Exact solving with CP-SAT: placement enumeration (:mod:`.placements`) and the region
model (:mod:`.window`) that the LNS, the whole-model solve and the prover build on."""
