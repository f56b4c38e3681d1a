-- The paper's policy class (eq. 6-7): theta = {alpha1..alpha6, beta, gamma2, gamma3} and the
-- look-ahead T. For every offered move u the host computes (ctx.features, in C++)
--   f1 = log(sum over the other pursuers of d(next, x_i) + alpha1 + 1)
--   f2 = sum over tau = 0..T of gamma2^tau * (mass of the predicted map p_e(t+1+tau) over the
--        cells first seen at step tau along the frontier-greedy path that starts with u)
--   f3 = sum over the quadrant R(x, u) of gamma3^d / n_d * p_e(t+1), d from the next cell
-- and the policy draws u with probability exp(beta * phi(u)) / sum, with
--   phi = alpha2 f1 + alpha3 F2 + alpha4 sqrt(F2) + alpha5 F3 + alpha6 sqrt(F3),
--   F2 = f2 / (1 - gamma2), F3 = f3 / (1 - gamma3).
-- The values below are a plain starting point; the searched ones are in boltzmann_10x10.json and
-- boltzmann_20x20.json (fms peg eval --policy lua/boltzmann.lua --params lua/boltzmann_20x20.json).
local P = {
  name = "boltzmann",
  params = {
    alpha1 = 0.0, alpha2 = 0.0, alpha3 = 1.0, alpha4 = 0.0, alpha5 = 0.0, alpha6 = 0.0,
    beta = 200.0, gamma2 = 0.8, gamma3 = 0.5, T = 5,
    use_reward = true, -- weight the maps by the operator's reward weights
  },
}

function P.act(ctx)
  local p = P.params
  local f = ctx.features(p.T, p.gamma2, p.gamma3, p.alpha1, p.use_reward)
  local phi, best = {}, -math.huge
  for a = 0, 8 do
    local e = f[a]
    if e then
      local v2 = p.gamma2 < 1 and e[2] / (1 - p.gamma2) or e[2]
      local v3 = p.gamma3 < 1 and e[3] / (1 - p.gamma3) or e[3]
      local v = p.alpha2 * e[1] + p.alpha3 * v2 + p.alpha4 * math.sqrt(v2)
        + p.alpha5 * v3 + p.alpha6 * math.sqrt(v3)
      phi[a] = v
      if v > best then
        best = v
      end
    end
  end
  local dist = {}
  for a, v in pairs(phi) do
    dist[a] = math.exp(p.beta * (v - best))
  end
  return dist
end

return P
