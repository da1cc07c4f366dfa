// VS Code client for the rayq language server: starts `rayq lsp` (the executable from the
// `rayq.path` setting) over stdio for every .scene file, and stops it when the extension is
// deactivated. Plain JavaScript: there is no build step.
'use strict';

const vscode = require('vscode');
const { LanguageClient, TransportKind } = require('vscode-languageclient/node');

/** @type {LanguageClient | undefined} */
let client;

function serverCommand() {
    const configured = vscode.workspace.getConfiguration('rayq').get('path');
    return typeof configured === 'string' && configured.trim() !== '' ? configured.trim() : 'rayq';
}

async function startClient() {
    const command = serverCommand();
    const executable = { command, args: ['lsp'], transport: TransportKind.stdio };
    client = new LanguageClient(
        'rayq',
        'rayq language server',
        { run: executable, debug: executable },
        { documentSelector: [{ scheme: 'file', language: 'rayq' }] },
    );
    try {
        await client.start();
    } catch (err) {
        client = undefined;
        const message = err && err.message ? err.message : String(err);
        vscode.window.showErrorMessage(
            `Could not start the rayq language server (\`${command} lsp\`): ${message}. ` +
                'Put rayq on your PATH or set `rayq.path` to the executable.',
        );
    }
}

async function stopClient() {
    if (!client) {
        return;
    }
    const running = client;
    client = undefined;
    try {
        await running.stop();
    } catch (_err) {
        // The server may already have exited; nothing more to do.
    }
}

/** @param {vscode.ExtensionContext} context */
async function activate(context) {
    context.subscriptions.push(
        vscode.commands.registerCommand('rayq.restartServer', async () => {
            await stopClient();
            await startClient();
        }),
        vscode.workspace.onDidChangeConfiguration(async (event) => {
            if (event.affectsConfiguration('rayq.path')) {
                await stopClient();
                await startClient();
            }
        }),
    );
    await startClient();
}

function deactivate() {
    return stopClient();
}

module.exports = { activate, deactivate };
