// Pressure corrector (pEqn.H of rhoPimpleFoam, volume-averaged).  From
//   A U = H + Fsrc - [eps] grad(p)
// the superficial mass flux is
//   phi = eps_f (rho_f HbyA_f.S + rhorAU_f ddtCorr + rhorAU_f Fsrc_f.S)
//       - Dp snGrad(p) |S|,   Dp = eps_f^2 rhorAU_f (A), eps_f rhorAU_f (B)
// and  d(eps rho)/dt + div(phi) = 0  with rho = rho* + psi (p - p*) gives
//   ddt(eps rho*) + eps psi correction(ddt(p)) + div(phiHbyA)
//       - laplacian(Dp, p) = 0

if (!pimple.SIMPLErho())
{
    rho = thermo.rho();
    epsRho = voidfraction*rho;
}

// Thermodynamic density needs to be updated by psi*d(p) after the
// pressure solution
const volScalarField psip0(psi*p);

volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rhorAUf("rhorAUf", fvc::interpolate(rho*rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

if (pimple.nCorrPISO() <= 1)
{
    tUEqn.clear();
}

surfaceScalarField phiHbyA
(
    "phiHbyA",
    voidfractionf
   *(
        fvc::interpolate(rho)*fvc::flux(HbyA)
      + rhorAUf*fvc::ddtCorr(epsRho, U, phi)
    )
);

if (particleSource)
{
    // Face flux of the explicit particle force (common/particleForceFlux.H)
    const surfaceScalarField phiForces(particleForceFlux(rhorAUf, Fsrc, Kimp, U, p));
    phiHbyA += voidfractionf*phiForces;
}

surfaceScalarField Dp
(
    "Dp",
    modelA ? voidfractionf*voidfractionf*rhorAUf : voidfractionf*rhorAUf
);

// Update the pressure BCs to ensure flux consistency:
// snGrad(p) = (phiHbyA - eps_b rho_b (U_b & S))/(|S| Dp)
constrainPressure(p, epsRho, U, phiHbyA, Dp);

// eps psi: d(eps rho)/dt = d(eps rho*)/dt + eps psi (p - p*)/dt
const volScalarField epsPsi("epsPsi", voidfraction*psi);

if (pimple.transonic())
{
    surfaceScalarField phid
    (
        "phid",
        (fvc::interpolate(psi)/fvc::interpolate(rho))*phiHbyA
    );

    phiHbyA -= fvc::interpolate(psi*p)*phiHbyA/fvc::interpolate(rho);

    fvScalarMatrix pDDtEqn
    (
        fvc::ddt(epsRho) + epsPsi*correction(fvm::ddt(p))
      + fvc::div(phiHbyA) + fvm::div(phid, p)
     ==
        fvOptions(psi, p, rho.name())
    );

    while (pimple.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn(pDDtEqn - fvm::laplacian(Dp, p));

        // Relax the pressure equation to ensure diagonal-dominance
        pEqn.relax();

        pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

        if (pimple.finalNonOrthogonalIter())
        {
            phi = phiHbyA + pEqn.flux();
        }
    }
}
else
{
    fvScalarMatrix pDDtEqn
    (
        fvc::ddt(epsRho) + epsPsi*correction(fvm::ddt(p))
      + fvc::div(phiHbyA)
     ==
        fvOptions(psi, p, rho.name())
    );

    while (pimple.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn(pDDtEqn - fvm::laplacian(Dp, p));

        pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

        if (pimple.finalNonOrthogonalIter())
        {
            phi = phiHbyA + pEqn.flux();
        }
    }
}

// Explicitly relax pressure for momentum corrector
p.relax();

if (particleSource)
{
    if (modelA)
    {
        U = HbyA + rAU*(Fsrc - voidfraction*fvc::grad(p));
    }
    else
    {
        U = HbyA + rAU*(Fsrc - fvc::grad(p));
    }
}
else if (modelA)
{
    U = HbyA - rAU*(voidfraction*fvc::grad(p));
}
else
{
    U = HbyA - rAU*fvc::grad(p);
}
U.correctBoundaryConditions();
fvOptions.correct(U);
K = 0.5*magSqr(U);

if (pressureControl.limit(p))
{
    p.correctBoundaryConditions();
}

thermo.correctRho(psi*p - psip0, rhoMin, rhoMax) ;

#include "epsRhoEqn.H"
#include "epsContinuityErrs.H"

rho = thermo.rho();
epsRho = voidfraction*rho;

if (thermo.dpdt())
{
    dpdt = fvc::ddt(p);
}
