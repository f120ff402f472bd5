// Pressure corrector.  From  A U = H + Fsrc - [eps] grad(p)  the
// superficial face flux is
//     phi = eps_f (phiHbyA + phiForces) - Dp snGrad(p) |S|
//     Dp  = eps_f^2 rAU_f (model A),  eps_f rAU_f (model B)
// and continuity  [d(eps)/dt] + div(phi) = 0  gives the pressure equation
//     laplacian(Dp, p) = div(eps_f (phiHbyA + phiForces)) [+ d(eps)/dt]

volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rAUf("rAUf", fvc::interpolate(rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

// Face flux of the explicit particle force (common/particleForceFlux.H)
const surfaceScalarField phiForces(particleForceFlux(rAUf, Fsrc, Kimp, U, p));

surfaceScalarField phiHbyA
(
    "phiHbyA",
    voidfractionf
   *(
        fvc::flux(HbyA)
      + rAUf*fvc::ddtCorr(voidfraction, U, phi)
    )
);

adjustPhi(phiHbyA, U, p);

phiHbyA += voidfractionf*phiForces;

surfaceScalarField Dp
(
    "Dp",
    modelA ? sqr(voidfractionf)*rAUf : voidfractionf*rAUf
);

// Update the fixedFluxPressure BCs for flux consistency:
// snGrad(p) = (phiHbyA - eps_b (U_b & S))/(|S| Dp)
constrainPressure(p, voidfraction, U, phiHbyA, Dp);

// Non-orthogonal pressure corrector loop
while (piso.correctNonOrthogonal())
{
    volScalarField pSource(fvc::div(phiHbyA));

    if (ddtVoidfraction)
    {
        pSource += fvc::ddt(voidfraction);
    }

    fvScalarMatrix pEqn
    (
        fvm::laplacian(Dp, p) == pSource
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p.select(piso.finalInnerIter())));

    if (piso.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux();
    }
}

#include "voidfractionContinuityErrs.H"

if (modelA)
{
    U = HbyA + rAU*(Fsrc - voidfraction*fvc::grad(p));
}
else
{
    U = HbyA + rAU*(Fsrc - fvc::grad(p));
}
U.correctBoundaryConditions();

// the driving gradient that keeps the mean flux (meanFlux.H; nothing without it)
meanFlux.correct(U, voidfraction, rAU, modelA);
