// Pressure corrector.  With A U = H - [eps] grad(p) the superficial flux is
//     phi = eps_f phiHbyA - Dp snGrad(p) |S|,
//     Dp  = eps_f^2 rAU_f (model A),  eps_f rAU_f (model B)
// and continuity  [d(eps)/dt] + div(phi) = 0  gives the pressure equation
//     laplacian(Dp, p) = div(phiHbyA) [+ d(eps)/dt]

volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rAUf("rAUf", fvc::interpolate(rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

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

surfaceScalarField Dp
(
    "Dp",
    modelA ? sqr(voidfractionf)*rAUf : voidfractionf*rAUf
);

// Update the pressure BCs to ensure flux consistency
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
    U = HbyA - rAU*voidfraction*fvc::grad(p);
}
else
{
    U = HbyA - rAU*fvc::grad(p);
}
U.correctBoundaryConditions();
