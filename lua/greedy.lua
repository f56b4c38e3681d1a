-- The paper's stochastic greedy pursuer (the "local-max" baseline of its reference [1]): every
-- offered move u is valued by the probability of having the evader in view at the next instant,
-- the mass of p_e(x_e(t+1) | Z^t) over the visibility region at the cell u leads to, and drawn
-- with the Boltzmann probability exp(beta * value) / sum (eq. 7). This is eq. 6 in its greedy
-- setting (alpha3 = 1, every other alpha 0, T = 0; docs/peg.md explains the reading). The host
-- samples the returned distribution with its own random stream.
local P = {
  name = "greedy",
  params = {
    beta = 15.0,       -- Boltzmann inverse temperature; large values approach argmax
    use_reward = true, -- weight the map by the operator's reward weights
  },
}

function P.act(ctx)
  local f = ctx.features(0, 0.0, 0.0, 0.0, P.params.use_reward)
  local best = -math.huge
  for a = 0, 8 do
    if f[a] and f[a][2] > best then
      best = f[a][2]
    end
  end
  local dist = {}
  for a = 0, 8 do
    if f[a] then
      dist[a] = math.exp(P.params.beta * (f[a][2] - best)) -- shifted by the maximum: no overflow
    end
  end
  return dist
end

return P
