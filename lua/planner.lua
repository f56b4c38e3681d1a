-- The online planner (issue 32; docs/peg.md, "The planner"): both pursuers' moves chosen
-- jointly, at every decision, by rollout search in C++ (ctx.plan) over the exact Bayes belief,
-- each simulation played by the game's own rules and filter. The joint plan is made at the first
-- pursuer's call and reused by the others' at the same decision; its random stream is the host's
-- (the decision draws), so a game replays for its seed.
--   sims: the simulations (rollouts) per decision, both pursuers together; 0 plays the base
--         policy alone (the rollouts' policy: the joint move with the most capture, view and
--         far mass, counting cells two pursuers cover once)
--   ms:   > 0 also stops the search after that much wall time (then not replayable); 0: none
--   depth, candidates: a rollout's steps (0: grid / 2 + 2) and the joint moves raced
local P = {
  name = "planner",
  params = { sims = 200, ms = 0, depth = 0, candidates = 12 },
}

function P.act(ctx)
  local p = P.params
  return ctx.plan(p.sims, p.ms, p.depth, p.candidates)
end

return P
