-- A policy that commands the vehicle through fms.vcl; the VCL text is given by a parameter so
-- that the check tool's test can feed it a good and a bad command.
return {
  name = "vcl issuer",
  params = { good = 1 },
  act = function(ctx)
    if ctx.params.good == 1 then
      fms.vcl("FlyTo (1, 2, -10) abs vel 3 mps")
    else
      fms.vcl("FlyTo (1, 2) abs")
    end
    return "STAY"
  end,
}
