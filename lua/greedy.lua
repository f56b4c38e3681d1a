-- Greedy pursuit (the "local-max" baseline of the paper's reference [1]): move to the
-- reachable cell whose visibility region holds the most evader probability, i.e. the best
-- chance of seeing (capturing) the evader at the next step. Ties go to the first action in
-- fms.ACTIONS order, so the policy is deterministic.
local P = {
  name = "greedy",
  params = {
    use_reward = true, -- weight the belief by the operator's reward weights
  },
}

local function score(ctx, x, y)
  if not P.params.use_reward then
    return ctx.visible_mass(x, y)
  end
  local s = 0.0
  for _, c in ipairs(ctx.visible_cells(x, y)) do
    s = s + ctx.value(c[1], c[2])
  end
  return s
end

function P.act(ctx)
  local x, y = ctx.pursuer(ctx.me)
  local best, best_score = fms.STAY, -1.0
  for a = 0, 8 do
    local nx, ny = ctx.move(x, y, a)
    local s = score(ctx, nx, ny)
    if s > best_score then
      best, best_score = a, s
    end
  end
  return best
end

return P
