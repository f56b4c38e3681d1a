-- A parametrised stochastic pursuit policy after eq. 6-7 of the paper: every action u gets a
-- value phi(u) from three features and is drawn with probability exp(beta*phi(u)) / sum.
--   f1: log(sum of king-move distances from the next cell to the other pursuers + alpha1 + 1)
--       (keep the pursuers spread out);
--   f2: discounted evader mass over the visibility regions along the frontier-greedy path of
--       T steps after u (each step moves to where the most not-yet-seen mass becomes visible);
--   f3: evader mass over the region R(x, u) ahead of the move (cells less than 45 degrees off
--       u's heading), weighted gamma3^d / n_d by distance d from the next cell (n_d: cells of R at
--       distance d), so that smaller heading changes are preferred.
-- f2 uses ctx.frontier_mass and f3 is ctx.heading_mass, both computed in C++.
-- The host samples the returned distribution with its own random stream. With alpha2 = alpha4
-- = alpha5 = alpha6 = 0 and T = 1 the policy is stochastic greedy with respect to p_e.
local P = {
  name = "boltzmann",
  params = {
    alpha1 = 1.0, alpha2 = 0.1, alpha3 = 1.0, alpha4 = 0.0, alpha5 = 1.0, alpha6 = 0.0,
    beta = 20.0, gamma2 = 0.8, gamma3 = 0.8, T = 3,
  },
}

local function f1(ctx, nx, ny)
  local s = 0
  for i = 1, ctx.n_pursuers do
    if i ~= ctx.me then
      local px, py = ctx.pursuer(i)
      s = s + ctx.dist(nx, ny, px, py)
    end
  end
  return math.log(s + P.params.alpha1 + 1)
end

local function f2(ctx, nx, ny)
  local g, T = P.params.gamma2, P.params.T
  local x, y = nx, ny
  local sum, disc = 0.0, g
  for _ = 1, T do
    sum = sum + disc * ctx.visible_mass(x, y)
    disc = disc * g
    local bx, by, best = x, y, -1.0
    for a = 0, 8 do
      local cx, cy = ctx.move(x, y, a)
      local m = ctx.frontier_mass(x, y, cx, cy)
      if m > best then
        bx, by, best = cx, cy, m
      end
    end
    x, y = bx, by
  end
  return sum
end

function P.act(ctx)
  local p = P.params
  local x, y = ctx.pursuer(ctx.me)
  local phi, best = {}, -math.huge
  for a = 0, 8 do
    local nx, ny = ctx.move(x, y, a)
    local v2 = f2(ctx, nx, ny) / (1 - p.gamma2)
    local v3 = ctx.heading_mass(x, y, a, p.gamma3) / (1 - p.gamma3)
    local v = p.alpha2 * f1(ctx, nx, ny) + p.alpha3 * v2 + p.alpha4 * math.sqrt(v2)
      + p.alpha5 * v3 + p.alpha6 * math.sqrt(v3)
    phi[a] = v
    if v > best then
      best = v
    end
  end
  local dist = {}
  for a = 0, 8 do
    dist[a] = math.exp(p.beta * (phi[a] - best)) -- shifted by the maximum: no overflow
  end
  return dist
end

return P
