// Momentum equation of the gas (kinematic form, divided by rho)
//
//   model A:  ddt(eps,U) + div(phi,U) - div(eps nu grad U) [- stress T]
//                 = -eps grad(p) + Ksl/rho (Us - U) + Fexp/rho
//   model B:  ... = -grad(p) + Ksl/(eps rho) (Us - U) + Fexp/(eps rho)
//
// The part -Kimp*U of the particle source is implicit (in the matrix);
// the explicit part Fsrc is applied like a body force: in the momentum
// predictor and as a face flux in the pressure equation (pEqn.H).

// Implicit coefficient [1/s] and explicit acceleration [m/s^2] of the
// particle source for the selected model
const volScalarField Kimp
(
    "Kimp",
    modelA ? Ksl/rho : Ksl/(rho*voidfraction)
);

// the driving acceleration of meanFlux (zero without it) acts as a pressure gradient
const dimensionedVector aMean("aMean", dimAcceleration, meanFlux.accel());

const volVectorField Fsrc
(
    "Fsrc",
    modelA
  ? Kimp*Us + Fexp/rho + voidfraction*aMean
  : Kimp*Us + Fexp/(rho*voidfraction) + aMean
);

fvVectorMatrix UEqn
(
    fvm::ddt(voidfraction, U)
  + fvm::div(phi, U)
  - fvm::laplacian(nu*voidfractionf, U)
  + fvm::Sp(Kimp, U)
);

if (fullViscousStress)
{
    // Remaining part of div(eps tau) for a Newtonian gas
    const volScalarField nuEps("nuEps", nu*voidfraction);
    UEqn -= fvc::div(nuEps*dev2(T(fvc::grad(U))));
}

if (piso.momentumPredictor())
{
    if (modelA)
    {
        solve(UEqn == Fsrc - voidfraction*fvc::grad(p));
    }
    else
    {
        solve(UEqn == Fsrc - fvc::grad(p));
    }
}
