// Sets snGrad(p) on fixedFluxPressure patches so that the boundary flux
// equals eps_b*(U_b & S) (cf. constrainPressure in finiteVolume).
// On fixed-velocity patches phiForces is zero, so the particle source is
// added here, evaluated with the boundary velocity:
//     snGrad(p) = [phiHbyA - eps (U & S) + eps rAU ((Fsrc - Kimp U) & S)]
//                 /(|S| Dp)
// i.e. at the patch the pressure gradient balances the particle force.

{
    volScalarField::Boundary& pBf = p.boundaryFieldRef();

    forAll(pBf, patchi)
    {
        if (isA<fixedFluxPressureFvPatchScalarField>(pBf[patchi]))
        {
            const fvPatchVectorField& Up = U.boundaryField()[patchi];
            const vectorField& Sfp = mesh.Sf().boundaryField()[patchi];
            const scalarField& epsfp = voidfractionf.boundaryField()[patchi];

            scalarField phiBalance
            (
                phiHbyA.boundaryField()[patchi] - epsfp*(Sfp & Up)
            );

            if (!Up.assignable())
            {
                phiBalance +=
                    epsfp*rAUf.boundaryField()[patchi]
                   *(
                        Sfp
                      & (
                            Fsrc.boundaryField()[patchi]
                          - Kimp.boundaryField()[patchi]*Up
                        )
                    );
            }

            refCast<fixedFluxPressureFvPatchScalarField>(pBf[patchi])
                .updateSnGrad
                (
                    phiBalance
                   /(mesh.magSf().boundaryField()[patchi]
                    *Dp.boundaryField()[patchi])
                );
        }
    }
}
